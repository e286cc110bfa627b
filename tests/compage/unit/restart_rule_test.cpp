// The restart rule of a process group, a pure function of what happened: policy, backoff,
// doubling, cap, the reset after a stable run, max_restarts.

#include <gtest/gtest.h>

#include <chrono>

#include "compage/config.hpp"
#include "runtime/restart_rule.hpp"

namespace {

using namespace std::chrono_literals;

// The whole rule: policy, backoff value, doubling, cap, reset.
TEST(RestartRule, PolicyBackoffDoublingCapAndReset) {
  using compage::runtime::decide_restart;
  using compage::runtime::RestartDecision;
  using Action = RestartDecision::Action;
  compage::ProcessConfig p;
  p.restart_backoff = 100ms;
  p.max_restarts = 0;  // no limit
  const compage::Duration brief = 10ms;
  p.restart = compage::RestartPolicy::never;
  EXPECT_EQ(decide_restart(p, true, brief, 0).action, Action::stay_down);
  p.restart = compage::RestartPolicy::on_failure;
  EXPECT_EQ(decide_restart(p, false, brief, 0).action, Action::stay_down) << "a clean exit is not a failure";
  EXPECT_EQ(decide_restart(p, true, brief, 0).action, Action::restart);
  p.restart = compage::RestartPolicy::always;
  EXPECT_EQ(decide_restart(p, false, brief, 0).action, Action::restart);

  // 100, 200, 400, 800 ms ... doubling for each restart in a row, at most 30 s.
  int restarts = 0;
  compage::Duration expected = 100ms;
  for (int i = 1; i <= 12; ++i) {
    const auto d = decide_restart(p, true, brief, restarts);
    ASSERT_EQ(d.action, Action::restart);
    EXPECT_EQ(d.restarts, i);
    EXPECT_EQ(d.delay, std::min<compage::Duration>(expected, 30s)) << "restart " << i;
    restarts = d.restarts;
    expected *= 2;
  }
  // A stable run (30 s, or 10 backoffs if longer) starts the backoff again.
  const auto after_stable = decide_restart(p, true, compage::runtime::stable_run(p), restarts);
  EXPECT_EQ(after_stable.restarts, 1);
  EXPECT_EQ(after_stable.delay, 100ms);
  EXPECT_EQ(compage::runtime::stable_run(p), 30s);
  p.restart_backoff = 5s;
  EXPECT_EQ(compage::runtime::stable_run(p), 50s);
  EXPECT_EQ(decide_restart(p, true, 49s, 3).restarts, 4) << "not stable yet: the count goes on";

  // max_restarts counts restarts in a row; a stable run resets it too.
  p.restart_backoff = 100ms;
  p.max_restarts = 2;
  EXPECT_EQ(decide_restart(p, true, brief, 1).action, Action::restart);
  EXPECT_EQ(decide_restart(p, true, brief, 2).action, Action::limit_reached);
  EXPECT_EQ(decide_restart(p, true, 30s, 2).action, Action::restart);
}

// The wait alone: the backoff doubled for each restart in a row before, never above 30 s.
TEST(RestartRule, DelayDoublesUpToTheCap) {
  using compage::runtime::max_restart_delay;
  using compage::runtime::restart_delay;
  EXPECT_EQ(restart_delay(100ms, 1), 100ms);
  EXPECT_EQ(restart_delay(100ms, 2), 200ms);
  EXPECT_EQ(restart_delay(100ms, 5), 1600ms);
  EXPECT_EQ(restart_delay(100ms, 1000), max_restart_delay) << "no overflow for a long series";
  EXPECT_EQ(restart_delay(20s, 2), 30s);
  EXPECT_EQ(restart_delay(45s, 1), 30s) << "a backoff above the cap is cut to it";
}

}  // namespace
