// DurationHistogram against exact values computed from the same data, LoopRecorder, and
// format_statistics.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "compage/statistics.hpp"

namespace {

using compage::DurationHistogram;
using compage::LoopRecorder;
using testing::HasSubstr;

// The histogram's stated relative error for percentiles.
constexpr double percentile_error = 1.0 / 64;

struct Exact {
  double mean = 0;
  double stddev = 0;
  double max = 0;
  std::vector<std::int64_t> sorted;
  // The value of rank ceil(q * n) (1-based), the definition the histogram approximates.
  double quantile(double q) const {
    const auto rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(sorted.size())));
    return static_cast<double>(sorted[std::max<std::size_t>(rank, 1) - 1]);
  }
};

Exact exact_of(std::vector<std::int64_t> values) {
  Exact e;
  long double sum = 0;
  for (auto v : values) sum += static_cast<long double>(v);
  e.mean = static_cast<double>(sum / static_cast<long double>(values.size()));
  long double squares = 0;
  for (auto v : values) squares += (static_cast<long double>(v) - e.mean) * (static_cast<long double>(v) - e.mean);
  e.stddev = static_cast<double>(std::sqrt(squares / static_cast<long double>(values.size() - 1)));
  std::sort(values.begin(), values.end());
  e.max = static_cast<double>(values.back());
  e.sorted = std::move(values);
  return e;
}

void expect_summary_matches(const std::vector<std::int64_t>& values, const char* what) {
  DurationHistogram h;
  for (auto v : values) h.add(v);
  const auto s = h.summary();
  const Exact e = exact_of(values);
  EXPECT_EQ(s.count, values.size()) << what;
  EXPECT_NEAR(s.mean_ns, e.mean, std::abs(e.mean) * 1e-9 + 1e-9) << what;
  EXPECT_NEAR(s.stddev_ns, e.stddev, e.stddev * 1e-6 + 1e-9) << what;
  EXPECT_EQ(s.max_ns, e.max) << what;
  EXPECT_NEAR(s.p50_ns, e.quantile(0.50), e.quantile(0.50) * percentile_error + 0.5) << what;
  EXPECT_NEAR(s.p99_ns, e.quantile(0.99), e.quantile(0.99) * percentile_error + 0.5) << what;
  EXPECT_LE(s.p99_ns, s.max_ns) << what;
  EXPECT_LE(s.p50_ns, s.p99_ns) << what;
}

TEST(DurationHistogram, EmptySummaryIsAllZero) {
  const auto s = DurationHistogram{}.summary();
  EXPECT_EQ(s.count, 0u);
  EXPECT_EQ(s.mean_ns, 0);
  EXPECT_EQ(s.stddev_ns, 0);
  EXPECT_EQ(s.p50_ns, 0);
  EXPECT_EQ(s.p99_ns, 0);
  EXPECT_EQ(s.max_ns, 0);
}

TEST(DurationHistogram, SingleValue) {
  DurationHistogram h;
  h.add(1'000'000);
  const auto s = h.summary();
  EXPECT_EQ(s.count, 1u);
  EXPECT_EQ(s.mean_ns, 1e6);
  EXPECT_EQ(s.stddev_ns, 0);  // undefined for one sample; reported as 0
  EXPECT_EQ(s.max_ns, 1e6);
  EXPECT_NEAR(s.p50_ns, 1e6, 1e6 * percentile_error);
  EXPECT_NEAR(s.p99_ns, 1e6, 1e6 * percentile_error);
}

TEST(DurationHistogram, SmallValuesAreExact) {
  std::vector<std::int64_t> values;
  for (std::int64_t v = 0; v < 64; ++v) values.push_back(v);
  DurationHistogram h;
  for (auto v : values) h.add(v);
  const auto s = h.summary();
  EXPECT_EQ(s.p50_ns, 31);  // rank 32 of 0..63
  EXPECT_EQ(s.p99_ns, 63);  // rank ceil(63.36) = 64
  EXPECT_EQ(s.max_ns, 63);
  EXPECT_DOUBLE_EQ(s.mean_ns, 31.5);
}

TEST(DurationHistogram, NegativeDurationsCountAsZero) {
  DurationHistogram h;
  h.add(-500);
  h.add(100);
  const auto s = h.summary();
  EXPECT_EQ(s.count, 2u);
  EXPECT_DOUBLE_EQ(s.mean_ns, 50);
  EXPECT_EQ(s.max_ns, 100);
}

TEST(DurationHistogram, UniformRandomDataWithinStatedError) {
  std::mt19937_64 rng(12345);
  std::uniform_int_distribution<std::int64_t> dist(1, 50'000'000);
  std::vector<std::int64_t> values(20000);
  for (auto& v : values) v = dist(rng);
  expect_summary_matches(values, "uniform 1 ns .. 50 ms");
}

TEST(DurationHistogram, LogNormalRandomDataWithinStatedError) {
  // Loop periods look like this: a narrow peak with a long tail.
  std::mt19937_64 rng(777);
  std::lognormal_distribution<double> dist(std::log(1e6), 0.3);
  std::vector<std::int64_t> values(50000);
  for (auto& v : values) v = static_cast<std::int64_t>(dist(rng));
  expect_summary_matches(values, "log-normal around 1 ms");
}

TEST(DurationHistogram, WideDynamicRangeWithinStatedError) {
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> exponent(0, 40);  // 1 ns .. ~18 min
  std::vector<std::int64_t> values(20000);
  for (auto& v : values) v = static_cast<std::int64_t>(std::exp2(exponent(rng)));
  expect_summary_matches(values, "log-uniform 1 ns .. 2^40 ns");
}

TEST(DurationHistogram, EveryPercentileOfSortedDataWithinStatedError) {
  // Many seeds and sizes: p50 and p99 must hold for small samples too.
  for (unsigned seed = 1; seed <= 20; ++seed) {
    std::mt19937_64 rng(seed);
    std::uniform_int_distribution<std::int64_t> dist(100, 10'000'000);
    std::vector<std::int64_t> values(seed * 37);
    for (auto& v : values) v = dist(rng);
    expect_summary_matches(values, "seeded sample");
  }
}

TEST(DurationHistogram, ResetForgetsEverything) {
  DurationHistogram h;
  h.add(5);
  h.reset();
  EXPECT_EQ(h.summary().count, 0u);
  h.add(7);
  EXPECT_EQ(h.summary().max_ns, 7);
}

TEST(LoopRecorder, PeriodicLoopCountsPeriodsExecutionAndLateness) {
  using Clock = LoopRecorder::Clock;
  using namespace std::chrono_literals;
  LoopRecorder recorder(10ms);
  const auto t0 = Clock::time_point{} + 1h;
  for (int i = 0; i < 5; ++i) {
    const auto deadline = t0 + i * 10ms;
    const auto start = deadline + 100us;
    recorder.record(deadline, start, start + 2ms);
  }
  recorder.count_overrun();
  const auto s = recorder.snapshot();
  EXPECT_EQ(s.iterations, 5u);
  EXPECT_EQ(s.overruns, 1u);
  EXPECT_EQ(s.nominal_period, 10ms);
  EXPECT_EQ(s.period.count, 4u);  // the first iteration has no period before it
  EXPECT_DOUBLE_EQ(s.period.mean_ns, 10e6);
  EXPECT_DOUBLE_EQ(s.period.stddev_ns, 0);
  EXPECT_EQ(s.execution.count, 5u);
  EXPECT_DOUBLE_EQ(s.execution.mean_ns, 2e6);
  EXPECT_EQ(s.lateness.count, 5u);
  EXPECT_DOUBLE_EQ(s.lateness.max_ns, 100e3);
}

TEST(LoopRecorder, FreeRunningLoopHasNoLateness) {
  using Clock = LoopRecorder::Clock;
  using namespace std::chrono_literals;
  LoopRecorder recorder;
  const auto t0 = Clock::time_point{} + 1h;
  recorder.record(t0, t0, t0 + 1ms);
  recorder.record(t0 + 3ms, t0 + 3ms, t0 + 4ms);
  const auto s = recorder.snapshot();
  EXPECT_EQ(s.iterations, 2u);
  EXPECT_EQ(s.nominal_period.count(), 0);
  EXPECT_EQ(s.lateness.count, 0u);
  EXPECT_DOUBLE_EQ(s.period.mean_ns, 3e6);
}

TEST(FormatStatistics, NamesTheFigures) {
  EXPECT_EQ(compage::format_statistics({}), "no iterations");
  using Clock = LoopRecorder::Clock;
  using namespace std::chrono_literals;
  LoopRecorder recorder(1ms);
  const auto t0 = Clock::time_point{} + 1h;
  for (int i = 0; i < 3; ++i) recorder.record(t0 + i * 1ms, t0 + i * 1ms, t0 + i * 1ms + 10us);
  const std::string text = compage::format_statistics(recorder.snapshot());
  EXPECT_THAT(text, HasSubstr("3 iterations"));
  EXPECT_THAT(text, HasSubstr("period mean 1.000 ms"));
  EXPECT_THAT(text, HasSubstr("exec mean 10.0 us"));
  EXPECT_THAT(text, HasSubstr("overruns 0"));
}

}  // namespace
