#pragma once
// The restart rule of a process group (docs/placement.md, "Supervision"), as pure functions
// of what happened, so that the rule itself is unit-tested (tests/compage/unit/restart_rule_test.cpp).

#include <algorithm>
#include <chrono>

#include "compage/config.hpp"

namespace compage::runtime {

/// The longest wait before a restart: the backoff doubles up to this.
inline constexpr Duration max_restart_delay = std::chrono::seconds(30);

/// How long a process must run for its next end to count as a new one: the backoff starts
/// again, and so does the count towards max_restarts.
inline Duration stable_run(const ProcessConfig& config) {
  return std::max<Duration>(Duration(std::chrono::seconds(30)), 10 * config.restart_backoff);
}

/// The wait before restart number `restart` (1 = the first in a row): the backoff, doubled
/// for each restart in a row before it, at most max_restart_delay.
inline Duration restart_delay(Duration backoff, int restart) {
  Duration delay = backoff;
  for (int i = 1; i < restart && delay < max_restart_delay; ++i) delay *= 2;
  return std::min(delay, max_restart_delay);
}

struct RestartDecision {
  enum class Action { stay_down, limit_reached, restart };
  Action action = Action::stay_down;
  int restarts = 0;   ///< restarts in a row, this one included when it restarts
  Duration delay{0};  ///< the wait before the restart
};

/// What to do when a process group ends (not during shutdown): `failed` (a signal or a
/// non-zero exit), after running for `ran`, with `restarts` restarts in a row before.
inline RestartDecision decide_restart(const ProcessConfig& config, bool failed, Duration ran, int restarts) {
  RestartDecision d;
  d.restarts = restarts > 0 && ran >= stable_run(config) ? 0 : restarts;
  const bool wanted =
      config.restart == RestartPolicy::always || (config.restart == RestartPolicy::on_failure && failed);
  if (!wanted) return d;
  if (config.max_restarts > 0 && d.restarts >= config.max_restarts) {
    d.action = RestartDecision::Action::limit_reached;
    return d;
  }
  d.action = RestartDecision::Action::restart;
  ++d.restarts;
  d.delay = restart_delay(config.restart_backoff, d.restarts);
  return d;
}

}  // namespace compage::runtime
