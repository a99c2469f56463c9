// Wall-clock time of stages, epochs and loops, on the monotonic clock (never set back).
#pragma once

#include <chrono>

namespace prefmarl {

using Clock = std::chrono::steady_clock;

// Seconds from `since` to now.
inline double Seconds(Clock::time_point since) { return std::chrono::duration<double>(Clock::now() - since).count(); }

}  // namespace prefmarl
