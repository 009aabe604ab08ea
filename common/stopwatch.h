// Wall-time helpers for progress lines, deadlines and measurements.
#ifndef CROWDRL_COMMON_STOPWATCH_H_
#define CROWDRL_COMMON_STOPWATCH_H_

#include <chrono>

namespace crowdrl {

using SteadyClock = std::chrono::steady_clock;

// Seconds from `start` to now.
inline double SecondsSince(SteadyClock::time_point start) {
  return std::chrono::duration<double>(SteadyClock::now() - start).count();
}

}  // namespace crowdrl

#endif  // CROWDRL_COMMON_STOPWATCH_H_
