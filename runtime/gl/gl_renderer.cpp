// GlRenderer: mode dispatch and statistics (see gl_renderer.h).
#include "runtime/gl/gl_renderer.h"

#include <algorithm>
#include <chrono>
#include <stdexcept>

#include "runtime/gl/brick_renderer.h"
#include "runtime/gl/column_splatter.h"
#include "runtime/gl/gpu_node_cache.h"
#include "runtime/gl/render_context.h"
#include "runtime/gl/resident_bricks.h"
#include "runtime/gl/resident_column.h"
#include "runtime/gl/resident_slabs.h"
#include "runtime/gl/slab_renderer.h"

namespace sphstream::runtime::gl {

GlRenderer::GlRenderer(std::shared_ptr<EglContext> context)
    : egl_(context ? std::move(context) : std::make_shared<EglContext>()),
      rc_(std::make_unique<RenderContext>(*egl_)) {}

GlRenderer::~GlRenderer() = default;

std::uint64_t GlRenderer::auto_gpu_cache_bytes() const {
  std::uint64_t kib = 0;
  if (egl_->has_extension("GL_NVX_gpu_memory_info")) {
    GLint total = 0;  // GL_GPU_MEMORY_INFO_TOTAL_AVAILABLE_MEMORY_NVX, KiB
    glGetIntegerv(0x9048, &total);
    kib = std::uint64_t(std::max(total, 0));
  } else if (egl_->has_extension("GL_ATI_meminfo")) {
    GLint free[4] = {};  // GL_VBO_FREE_MEMORY_ATI: total free KiB first
    glGetIntegerv(0x87FB, free);
    kib = std::uint64_t(std::max(free[0], 0));
  }
  return kib > 0 ? kib * 1024 / 4 : std::uint64_t(1) << 30;
}

bool GlRenderer::keeps_nodes(const RenderSettings& s) const {
  if (!cache_) return false;
  if (s.mode == RenderMode::Column) return true;
  return s.field.is_density() && !s.field.normalize;
}

void GlRenderer::set_gpu_cache(std::uint64_t bytes) {
  cache_ = bytes > 0 ? std::make_unique<GpuNodeCache>(bytes, &rc_->tally()) : nullptr;
}

RenderResult GlRenderer::render(const Frame& frame) {
  const auto t0 = std::chrono::steady_clock::now();
  RenderResult result;
  RenderStats& stats = result.stats;
  stats.backend = "gl";
  stats.device = egl_->device();
  stats.particles_in_view = frame.in_view();
  stats.extra = nlohmann::json::object();
  rc_->tally().peak = rc_->tally().current;  // persistent tables count towards the peak
  if (frame.settings.mode == RenderMode::Column) {
    stats.grid_columns = frame.view.camera().width;
    stats.grid_rows = frame.view.camera().height;
    if (frame.fit_depth) {  // keyed parts, depth left to us: only with a cache (keeps_nodes)
      if (!cache_ || !frame.world || frame.world->keys().empty())
        throw std::logic_error("GlRenderer: a frame of resident parts without a GPU node cache");
      ResidentColumnResult r = render_resident_column(*rc_, *cache_, frame, stats, column_part_);
      result.image = std::move(r.image);
      result.depth = r.depth;
    } else {
      result.image = render_column(*rc_, frame, stats, column_part_);
    }
  } else if (frame.fit_depth) {  // keyed parts (keeps_nodes)
    if (!cache_ || !frame.world || frame.world->keys().empty())
      throw std::logic_error("GlRenderer: a volume frame of resident parts without a cache");
    ResidentSlabsResult r =
        frame.settings.grid == GridKind::Full
            ? render_resident_slabs(*rc_, *cache_, frame, stats, slab_candidates_)
            : render_resident_bricks(*rc_, *cache_, frame, stats, slab_candidates_);
    result.image = std::move(r.image);
    result.depth = r.depth;
    result.settings = std::move(r.settings);
  } else if (frame.settings.grid == GridKind::Adaptive) {
    result.image = render_bricks(*rc_, frame, stats);
  } else {
    result.image = render_slabs(*rc_, frame, stats);
  }
  stats.gpu_bytes = rc_->tally().peak;
  stats.stage_seconds["total"] =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

GridSamples GlRenderer::resample(const Frame& frame, const PerspectiveGrid& grid, int k0, int k1) {
  return resample_slices(*rc_, frame, grid, k0, k1);
}

}  // namespace sphstream::runtime::gl
