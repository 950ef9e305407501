// GlRenderer: the OpenGL 4.5 renderer (runtime::Renderer) over a headless EGL context.
//
//   column          — column_splatter.h: per-particle line integrals splatted into an image with
//                     a 2D level of detail; no 3D grid.
//   dvr, iso, mixed — slab_renderer.h: the perspective grid in slabs front to back; per slab the
//                     candidate particles are resampled at the true vertex positions, then the
//                     slab is ray-cast and composited (compositing.h) with early termination;
//                     brick_renderer.h on the adaptive grid.
// With a GPU node cache (set_gpu_cache), frames of a keyed source keep its parts on the GPU
// (resident_column.h, resident_slabs.h, resident_bricks.h).
// Particles are uploaded camera-relative in float (ViewParticles is already view space) with
// their widened smoothing lengths. Results match ReferenceRenderer at the same discretisation
// up to float precision (tests/gl).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>

#include "runtime/core/column_splats.h"
#include "runtime/core/grid_samples.h"
#include "runtime/core/perspective_grid.h"
#include "runtime/core/renderer.h"
#include "runtime/gl/egl_context.h"

namespace sphstream::runtime::gl {

class RenderContext;
class GpuNodeCache;

class GlRenderer : public Renderer {
 public:
  // Creates its own EglContext when `context` is null. The context must be current on the
  // calling thread for every call.
  explicit GlRenderer(std::shared_ptr<EglContext> context = nullptr);
  ~GlRenderer() override;

  RenderResult render(const Frame& frame) override;
  // The column mode prepares its splats from the batches themselves (world_particles.h).
  bool reads_world(const RenderSettings& s) const override { return s.mode == RenderMode::Column; }
  // With a GPU node cache, frames of keyed parts draw from it: the column mode
  // (resident_column.h), and the volume modes of the density field (resident_slabs.h on the
  // full grid, resident_bricks.h on the adaptive one).
  bool keeps_nodes(const RenderSettings& s) const override;
  // Keeps frames' parts resident within `bytes` of GPU memory (`--gpu-cache`; 0: none, every
  // frame prepares its splats on the host and uploads them).
  void set_gpu_cache(std::uint64_t bytes);
  // `--gpu-cache auto`: a quarter of the memory the driver says the GPU has
  // (GL_NVX_gpu_memory_info, GL_ATI_meminfo), or 1 GiB where it says nothing (llvmpipe, whose
  // buffers are host memory).
  std::uint64_t auto_gpu_cache_bytes() const;

  // The GPU's resampled numerator (and denominator when normalising) at the vertices of slices
  // [k0, k1) of `grid`, for comparison with reference_resample.
  GridSamples resample(const Frame& frame, const PerspectiveGrid& grid, int k0, int k1);

  // Particles a column frame prepares and draws at a time (column_splatter.h; tests and
  // benchmarks change it).
  void set_column_part(std::size_t particles) { column_part_ = particles; }
  // The most candidates a volume frame of resident parts places at a time (resident_slabs.h,
  // resident_bricks.h; 0: an SSBO block's; tests make it small).
  void set_slab_candidates(std::size_t particles) { slab_candidates_ = particles; }

  EglContext& context() { return *egl_; }
  const std::string& device() const { return egl_->device(); }

 private:
  std::shared_ptr<EglContext> egl_;
  std::unique_ptr<RenderContext> rc_;
  std::unique_ptr<GpuNodeCache> cache_;  // after rc_: its buffers go before the context's tally
  std::size_t column_part_ = kColumnPart;
  std::size_t slab_candidates_ = 0;
};

}  // namespace sphstream::runtime::gl
