#pragma once
// The one clock for wall-time splits (solve, evaluations, runner timeouts).
#include <chrono>

namespace motopt {

/// Seconds on the steady clock.
inline double steady_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace motopt
