// The plugin loader with real .so files: good plugins, another ABI version, an undefined
// symbol, a duplicate component name, a library without components, missing files.
//
// The registry is process-wide and plugins are never unloaded, so each test works whether
// it runs alone (as under ctest) or after the others in one process: a bad plugin whose
// refusal a test checks is loaded through a fresh copy of its own (a new file is a new
// library to the dynamic loader, so its registrations run again).

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <string>

#include "compage/component.hpp"
#include "compage/config.hpp"
#include "compage/error.hpp"
#include "compage/registry.hpp"
#include "test_support.hpp"

namespace {

namespace fs = std::filesystem;
using compage_test::error_message;
using compage_test::TempDir;
using testing::HasSubstr;
using testing::Not;

compage::ComponentRegistry& registry() { return compage::ComponentRegistry::global(); }

/// A copy of `plugin` in `dir`, under `name`.
fs::path copy_of(const TempDir& dir, const fs::path& plugin, const std::string& name) {
  const fs::path target = dir / name;
  fs::copy_file(plugin, target);
  return target;
}

TEST(Loader, ScanOfTheGoodDirectoryLoadsEveryPluginWithoutFailure) {
  const auto report = registry().scan({COMPAGE_TEST_GOOD_DIR});
  EXPECT_TRUE(report.failures.empty()) << (report.failures.empty() ? "" : report.failures[0].message);
  ASSERT_EQ(report.loaded.size(), 2u);
  EXPECT_EQ(report.loaded[0].filename(), "compage_test_components.so");
  EXPECT_EQ(report.loaded[1].filename(), "compage_test_more.so");
  EXPECT_TRUE(registry().failures().empty());

  for (const char* name : {"test_counter", "test_worker", "test_throwing_constructor", "test_throwing_loop",
                           "test_stubborn", "test_recorder", "test_all_types"}) {
    const auto* info = registry().find(name);
    ASSERT_NE(info, nullptr) << name;
    EXPECT_EQ(info->plugin, fs::canonical(COMPAGE_TEST_GOOD_PLUGIN)) << name;
    ASSERT_NE(info->schema, nullptr) << name;
    ASSERT_NE(info->descriptor, nullptr) << name;
    EXPECT_EQ(info->descriptor->abi_version, static_cast<std::uint32_t>(COMPAGE_ABI_VERSION));
    EXPECT_FALSE(info->summary.empty()) << name;
  }
  const auto* ticker = registry().find("test_ticker");
  ASSERT_NE(ticker, nullptr);
  EXPECT_EQ(ticker->plugin, fs::canonical(COMPAGE_TEST_MORE_PLUGIN));
  EXPECT_TRUE(ticker->periodic);
  EXPECT_EQ(ticker->default_rate_hz, 50);
  EXPECT_TRUE(registry().find("test_counter")->periodic);
  EXPECT_EQ(registry().find("test_counter")->default_rate_hz, 0);
  EXPECT_FALSE(registry().find("test_worker")->periodic);
  EXPECT_EQ(registry().find("test_all_types")->schema->size(), 13u);
  EXPECT_EQ(registry().find("no_such_component"), nullptr);

  const auto names = registry().names();
  EXPECT_NE(std::find(names.begin(), names.end(), "test_recorder"), names.end());
  const auto components = registry().components();
  EXPECT_TRUE(std::is_sorted(components.begin(), components.end(),
                             [](const auto& a, const auto& b) { return a.name < b.name; }));
}

TEST(Loader, LoadingTheSamePluginAgainIsHarmless) {
  registry().load(COMPAGE_TEST_GOOD_PLUGIN);
  registry().load(COMPAGE_TEST_MORE_PLUGIN);
  const auto count = registry().names().size();
  EXPECT_NO_THROW(registry().load(COMPAGE_TEST_GOOD_PLUGIN));
  EXPECT_NO_THROW(registry().scan({COMPAGE_TEST_GOOD_DIR, COMPAGE_TEST_GOOD_DIR}));
  EXPECT_EQ(registry().names().size(), count);
  TempDir dir;
  fs::create_symlink(COMPAGE_TEST_GOOD_PLUGIN, dir / "link.so");
  EXPECT_NO_THROW(registry().load(dir / "link.so"));  // the same file under another name
  EXPECT_EQ(registry().find("test_counter")->plugin, fs::canonical(COMPAGE_TEST_GOOD_PLUGIN));
}

TEST(Loader, AnotherAbiVersionIsRefusedNamingTheFileAndBothVersions) {
  TempDir dir;
  const auto plugin = copy_of(dir, COMPAGE_TEST_ABI_PLUGIN, "abi999.so");
  const std::string message = error_message([&] { registry().load(plugin); });
  EXPECT_THAT(message, HasSubstr(plugin.string() + ": plugin refused:"));
  EXPECT_THAT(message, HasSubstr("built against compage ABI version 999, but this compage has ABI version " +
                                 std::to_string(COMPAGE_ABI_VERSION) + "; rebuild the plugin"));
  EXPECT_EQ(registry().find("test_abi_mismatch"), nullptr);
}

TEST(Loader, ARefusedPluginStaysRefusedWhenLoadedAgain) {
  TempDir dir;
  const auto plugin = copy_of(dir, COMPAGE_TEST_ABI_PLUGIN, "abi999_twice.so");
  const std::string first = error_message([&] { registry().load(plugin); });
  const std::string second = error_message([&] { registry().load(plugin); });
  EXPECT_THAT(first, HasSubstr("built against compage ABI version 999"));
  EXPECT_EQ(first, second);
}

TEST(Loader, AnUndefinedSymbolIsRefusedNamingTheFileAndTheSymbol) {
  TempDir dir;
  const auto plugin = copy_of(dir, COMPAGE_TEST_UNDEFINED_PLUGIN, "unresolved.so");
  const std::string message = error_message([&] { registry().load(plugin); });
  EXPECT_THAT(message, HasSubstr(plugin.string() + ": cannot load plugin: "));
  EXPECT_THAT(message, HasSubstr("undefined symbol: compage_test_symbol_defined_nowhere"));
  EXPECT_EQ(registry().find("test_undefined_symbol"), nullptr);
}

TEST(Loader, ADuplicateComponentNameIsRefusedNamingBothFiles) {
  registry().load(COMPAGE_TEST_GOOD_PLUGIN);
  TempDir dir;
  const auto plugin = copy_of(dir, COMPAGE_TEST_DUPLICATE_PLUGIN, "second_counter.so");
  const std::string message = error_message([&] { registry().load(plugin); });
  EXPECT_THAT(message, HasSubstr(plugin.string() + ": plugin refused:"));
  EXPECT_THAT(message, HasSubstr("component 'test_counter' is already provided by " +
                                 fs::canonical(COMPAGE_TEST_GOOD_PLUGIN).string()));
  // The first one stays.
  EXPECT_EQ(registry().find("test_counter")->plugin, fs::canonical(COMPAGE_TEST_GOOD_PLUGIN));
  EXPECT_EQ(registry().find("test_counter")->default_rate_hz, 0);
}

TEST(Loader, ALibraryWithoutComponentsIsRefused) {
  TempDir dir;
  const auto plugin = copy_of(dir, COMPAGE_TEST_EMPTY_PLUGIN, "nothing.so");
  const std::string message = error_message([&] { registry().load(plugin); });
  EXPECT_THAT(message, HasSubstr(plugin.string() + ": holds no compage component"));
}

TEST(Loader, MissingFileDirectoryAndNotALibrary) {
  TempDir dir;
  EXPECT_EQ(error_message([&] { registry().load(dir / "absent.so"); }),
            (dir / "absent.so").string() + ": plugin file not found");
  EXPECT_EQ(error_message([&] { registry().load(dir.path()); }), dir.path().string() + ": not a regular file");
  const auto text = dir.write("text.so", "this is not an ELF file\n");
  EXPECT_THAT(error_message([&] { registry().load(text); }), HasSubstr(text.string() + ": cannot load plugin: "));
}

TEST(Loader, ScanCollectsEveryFailureAndLoadsTheRest) {
  registry().load(COMPAGE_TEST_GOOD_PLUGIN);
  TempDir dir;
  fs::create_symlink(COMPAGE_TEST_GOOD_PLUGIN, dir / "a_good.so");
  copy_of(dir, COMPAGE_TEST_ABI_PLUGIN, "b_abi.so");
  copy_of(dir, COMPAGE_TEST_UNDEFINED_PLUGIN, "c_undefined.so");
  copy_of(dir, COMPAGE_TEST_EMPTY_PLUGIN, "d_empty.so");
  copy_of(dir, COMPAGE_TEST_DUPLICATE_PLUGIN, "e_duplicate.so");
  dir.write("f_not_a_plugin.txt", "ignored: not a .so");
  fs::create_directory(dir / "g_directory.so");

  const auto report = registry().scan({dir.path(), dir / "missing-directory"});
  ASSERT_EQ(report.loaded.size(), 1u);
  EXPECT_EQ(report.loaded[0].filename(), "a_good.so");
  ASSERT_EQ(report.failures.size(), 4u);
  EXPECT_EQ(report.failures[0].file.filename(), "b_abi.so");
  EXPECT_THAT(report.failures[0].message, HasSubstr("b_abi.so: plugin refused:"));
  EXPECT_THAT(report.failures[0].message, HasSubstr("ABI version 999"));
  EXPECT_EQ(report.failures[1].file.filename(), "c_undefined.so");
  EXPECT_THAT(report.failures[1].message, HasSubstr("compage_test_symbol_defined_nowhere"));
  EXPECT_EQ(report.failures[2].file.filename(), "d_empty.so");
  EXPECT_THAT(report.failures[2].message, HasSubstr("holds no compage component"));
  EXPECT_EQ(report.failures[3].file.filename(), "e_duplicate.so");
  EXPECT_THAT(report.failures[3].message, HasSubstr("already provided by"));
  EXPECT_EQ(registry().failures().size(), 4u);  // kept to explain an unknown component later
}

TEST(Loader, EarlierDirectoriesShadowFilesOfTheSameName) {
  TempDir first;
  TempDir second;
  fs::create_symlink(COMPAGE_TEST_GOOD_PLUGIN, first / "plugin.so");
  copy_of(second, COMPAGE_TEST_ABI_PLUGIN, "plugin.so");  // would fail if it were loaded
  const auto report = registry().scan({first.path(), second.path()});
  EXPECT_TRUE(report.failures.empty());
  ASSERT_EQ(report.loaded.size(), 1u);
  EXPECT_EQ(report.loaded[0], first / "plugin.so");
}

TEST(Loader, UnknownComponentNotesThePluginsThatFailed) {
  registry().load(COMPAGE_TEST_GOOD_PLUGIN);
  TempDir dir;
  copy_of(dir, COMPAGE_TEST_ABI_PLUGIN, "future.so");
  (void)registry().scan({dir.path()});
  const std::string message =
      error_message([&] { (void)compage::parse_system_config("[test_abi_mismatch:x]\n", "s.ini", registry()); });
  EXPECT_THAT(message, HasSubstr("s.ini:1: [test_abi_mismatch:x] unknown component 'test_abi_mismatch'"));
  EXPECT_THAT(message, HasSubstr("note: a plugin failed to load: " + (dir / "future.so").string()));
}

// Real processes (the registry is process-wide): `compage validate` indexes the plugin
// directory and opens only the plugin the .ini needs.
TEST(Loader, IndexOpensOnlyThePluginsASystemUses) {
  TempDir dir;
  copy_of(dir, COMPAGE_TEST_PORTS_PLUGIN, "a_ports.so");
  copy_of(dir, COMPAGE_TEST_UNDEFINED_PLUGIN, "b_unresolved.so");  // exports a component, cannot load
  {  // unreadable symbol tables (a truncated plugin, garbage): opened at once and refused, never a crash
    const auto whole = compage_test::read_file(COMPAGE_TEST_PORTS_PLUGIN);
    dir.write("c_truncated.so", whole.substr(0, 3000));
    dir.write("d_garbage.so", std::string("\x7f" "ELF\x02\x01\x01", 7) + std::string(200, '\xff'));
  }
  const auto good = dir.write("good.ini", "[number_source:src]\nout.out = numbers\n[number_sink:sink]\nin.in = numbers\n");
  const auto bad = dir.write("bad.ini", "[test_undefined_symbol:x]\n");
  const auto run = [&](const fs::path& ini, const std::string& log_name) {
    const auto log = dir / log_name;
    const pid_t pid = compage_test::spawn({COMPAGE_TEST_CLI, "validate", ini.string(), "-P", dir.path().string()}, log);
    const int code = compage_test::wait_exit(pid, std::chrono::seconds(30));
    return std::make_pair(code, compage_test::read_file(log));
  };
  const auto [good_code, good_text] = run(good, "good.log");
  EXPECT_EQ(good_code, 0) << good_text;
  EXPECT_THAT(good_text, Not(HasSubstr("b_unresolved.so"))) << "never opened";
  const auto [bad_code, bad_text] = run(bad, "bad.log");
  EXPECT_EQ(bad_code, 2) << bad_text;
  EXPECT_THAT(bad_text, HasSubstr("bad.ini:1: [test_undefined_symbol:x] unknown component 'test_undefined_symbol'"));
  EXPECT_THAT(bad_text, HasSubstr("note: a plugin failed to load: " + (dir / "b_unresolved.so").string()));
  EXPECT_THAT(bad_text, HasSubstr("undefined symbol"));
  // `compage list` opens everything and names each refused file.
  const auto log = dir / "list.log";
  const pid_t pid = compage_test::spawn({COMPAGE_TEST_CLI, "list", "-P", dir.path().string()}, log);
  EXPECT_EQ(compage_test::wait_exit(pid, std::chrono::seconds(30)), 1);
  const auto text = compage_test::read_file(log);
  EXPECT_THAT(text, HasSubstr("c_truncated.so: cannot load plugin: truncated"));
  EXPECT_THAT(text, HasSubstr("d_garbage.so: cannot load plugin:"));
  EXPECT_THAT(text, HasSubstr("number_source"));
}

TEST(Loader, SearchPathOrder) {
  ::setenv("COMPAGE_PLUGIN_PATH", "/env/one:/env/two", 1);
  const auto path = compage::default_plugin_search_path({"/extra"});
  ::unsetenv("COMPAGE_PLUGIN_PATH");
  ASSERT_GE(path.size(), 4u);
  EXPECT_EQ(path[0], "/extra");
  EXPECT_EQ(path[1], "/env/one");
  EXPECT_EQ(path[2], "/env/two");
  // Then the lib/compage folder next to this program.
  const auto exe = fs::read_symlink("/proc/self/exe");
  EXPECT_EQ(path[3], (exe.parent_path() / ".." / "lib" / "compage").lexically_normal());
}

}  // namespace
