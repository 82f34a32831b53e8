#pragma once
// Wall time of a stage, for reports and progress (never for physics).

#include <chrono>

namespace mrnav {

using WallClock = std::chrono::steady_clock;

inline double seconds_since(WallClock::time_point t0) { return std::chrono::duration<double>(WallClock::now() - t0).count(); }

}  // namespace mrnav
