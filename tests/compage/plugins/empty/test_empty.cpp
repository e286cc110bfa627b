// A shared library with no component in it.
extern "C" __attribute__((visibility("default"))) int compage_test_not_a_component() { return 42; }
