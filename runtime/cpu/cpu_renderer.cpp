// CpuRenderer::render: mode dispatch and the statistics every mode reports (cpu_renderer.h).
#include "runtime/cpu/cpu_renderer.h"

#include <tbb/task_arena.h>

#include <chrono>
#include <string>

#include "runtime/cpu/cpu_column.h"
#include "runtime/cpu/cpu_volume.h"

namespace sphstream::runtime::cpu {

RenderResult CpuRenderer::render(const Frame& frame) {
  const auto t0 = std::chrono::steady_clock::now();
  RenderResult result;
  RenderStats& stats = result.stats;
  stats.backend = "cpu";
  stats.device = "cpu (" + std::to_string(tbb::this_task_arena::max_concurrency()) + " threads)";
  stats.particles_in_view = frame.in_view();
  stats.extra = nlohmann::json::object();
  stats.grid_columns = frame.view.camera().width;
  stats.grid_rows = frame.view.camera().height;
  const bool column = frame.settings.mode == RenderMode::Column;
  if (column)
    result.image = render_column(frame, stats);
  else if (frame.depth.empty || frame.particles.size() == 0 ||
           !(frame.depth.z_far > frame.depth.z_near))
    result.image = Image(stats.grid_columns, stats.grid_rows, 4);  // black, A = 0
  else
    result.image = render_volume(frame, stats);
  stats.stage_seconds["total"] =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

}  // namespace sphstream::runtime::cpu
