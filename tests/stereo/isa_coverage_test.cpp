// Which kernel ISAs this run covers. The SIMD suites are instantiated for supported_isas()
// only, so on a CPU without AVX-512 the avx512 kernels run in no test at all; this test says
// so instead of letting a green run suggest otherwise. It counts the tests registered per ISA
// (the `/avx2` ... suffixes of the parameterised suites, the same list ctest runs), prints one
// line, `stereo ISA coverage: ...`, records one property per ISA in the XML report, and
// scripts/test repeats the line at the end of a run.

#include <gtest/gtest.h>

#include <iostream>
#include <map>
#include <string>

#include "stereo/isa.hpp"

namespace stereo {
namespace {

// Registered tests whose parameter is `isa` ("Suite.Name/avx2"), in this binary.
int tests_for(Isa isa) {
  const std::string suffix = "/" + to_string(isa);
  int count = 0;
  const auto& unit = *testing::UnitTest::GetInstance();
  for (int s = 0; s < unit.total_test_suite_count(); ++s) {
    const auto& suite = *unit.GetTestSuite(s);
    for (int t = 0; t < suite.total_test_count(); ++t) {
      const std::string name = suite.GetTestInfo(t)->name();
      if (name.size() > suffix.size() &&
          name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0)
        ++count;
    }
  }
  return count;
}

TEST(IsaCoverage, ReportsWhichKernelIsasRanAndWhichTheCpuLacks) {
  std::string ran, not_run;
  for (const Isa isa : {Isa::scalar, Isa::avx2, Isa::avx512, Isa::avx512_bitalg}) {
    const int count = tests_for(isa);
    const std::string name = to_string(isa);
    if (isa_supported(isa)) {
      EXPECT_GT(count, 0) << name << " is supported by this CPU but no test runs its kernels";
      ran += " " + name + " (" + std::to_string(count) + " test instances)";
      RecordProperty("isa_" + name, "instantiated in " + std::to_string(count) + " tests");
    } else {
      EXPECT_EQ(count, 0) << name;
      not_run += " " + name;
      RecordProperty("isa_" + name, "not run: this CPU lacks it");
    }
  }
  RecordProperty("isa_automatic", to_string(detect_isa()));
  std::cout << "stereo ISA coverage: ran" << ran
            << "; not run, this CPU lacks them:" << (not_run.empty() ? " none" : not_run)
            << "; automatic = " << to_string(detect_isa()) << std::endl;
}

}  // namespace
}  // namespace stereo
