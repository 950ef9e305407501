// Stage timing for RenderStats::stage_seconds and the programs' reports: wall time on a steady
// clock (GL timer queries are meaningless on llvmpipe, and the CPU stages run on every core).
#pragma once

#include <chrono>

namespace sphstream::runtime {

using Clock = std::chrono::steady_clock;

inline double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

}  // namespace sphstream::runtime
