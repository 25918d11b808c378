// Wall-clock milliseconds for the timings the engine and the app report (one definition).
#pragma once

#include <chrono>

namespace vantage {

using SteadyClock = std::chrono::steady_clock;

// Milliseconds elapsed since t0.
inline double msSince(SteadyClock::time_point t0) {
    return std::chrono::duration<double, std::milli>(SteadyClock::now() - t0).count();
}

}  // namespace vantage
