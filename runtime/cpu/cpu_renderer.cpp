// CpuRenderer::render: mode dispatch and the statistics every mode reports (cpu_renderer.h).
#include "runtime/cpu/cpu_renderer.h"

#include <tbb/task_arena.h>

#include <chrono>
#include <stdexcept>
#include <string>

#include "runtime/cpu/cpu_column.h"

namespace sphstream::runtime::cpu {

RenderResult CpuRenderer::render(const Frame& frame) {
  if (!supports(frame.settings.mode))
    throw std::invalid_argument(
        "the cpu backend renders --mode column only so far; use --backend gl or reference (or "
        "auto) for dvr, iso and mixed");
  const auto t0 = std::chrono::steady_clock::now();
  RenderResult result;
  RenderStats& stats = result.stats;
  stats.backend = "cpu";
  stats.device = "cpu (" + std::to_string(tbb::this_task_arena::max_concurrency()) + " threads)";
  stats.particles_in_view = frame.particles.size();
  stats.extra = nlohmann::json::object();
  stats.grid_columns = frame.view.camera().width;
  stats.grid_rows = frame.view.camera().height;
  result.image = render_column(frame, stats);
  stats.stage_seconds["total"] =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

}  // namespace sphstream::runtime::cpu
