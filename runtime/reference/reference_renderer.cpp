// ReferenceRenderer::render: dispatch to the mode (reference_modes.h), the empty frustum, and the
// statistics every mode reports.
#include "runtime/reference/reference_renderer.h"

#include <tbb/task_arena.h>

#include <chrono>
#include <string>

#include "runtime/reference/reference_modes.h"

namespace sphstream::runtime {

RenderResult ReferenceRenderer::render(const Frame& frame) {
  const auto start = std::chrono::steady_clock::now();
  const Camera& cam = frame.view.camera();
  const bool column = frame.settings.mode == RenderMode::Column;
  RenderResult result;
  if (frame.depth.empty || frame.particles.size() == 0 ||
      !(frame.depth.z_far > frame.depth.z_near)) {
    result.image = Image(cam.width, cam.height, column ? 1 : 4);  // black, A = 0
  } else {
    result = column                                      ? render_column_reference(frame)
             : frame.settings.grid == GridKind::Adaptive ? render_adaptive_reference(frame)
                                                         : render_volume_reference(frame);
  }
  RenderStats& st = result.stats;
  st.backend = "reference";
  st.device = "cpu (" + std::to_string(tbb::this_task_arena::max_concurrency()) + " threads)";
  st.particles_in_view = frame.particles.size();
  st.stage_seconds["total"] =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace sphstream::runtime
