// Adaptive-grid frames over resident parts (resident_bricks.h).
#include "runtime/gl/resident_bricks.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "runtime/core/brick_grid.h"
#include "runtime/core/perspective_grid.h"
#include "runtime/core/stage_timer.h"
#include "runtime/gl/brick_march.h"
#include "runtime/gl/resident_parts.h"
#include "runtime/gl/volume_placer.h"

namespace sphstream::runtime::gl {

namespace {

// A class's entries as passes 6 and 7 placed them, bucketed by their first slab.
class ResidentBrickClass : public ResidentClass {
 public:
  ResidentBrickClass(int c, const EntryArrays& arrays)
      : ResidentClass((c / 2) % kBrickLevels, c % 2 == 1, c >= 2 * kBrickLevels, arrays, c) {
    // The running maximum of the buckets' last slab reached.
    std::uint32_t last = 0;
    for (std::size_t b = 0; b < arrays.buckets(); ++b) {
      if (arrays.count(c, b)) last = std::max(last, arrays.maximum(c, b));
      last_prefix_.push_back(last);
    }
  }
  // Slab s: buckets [0, s], from the first whose last slab reaches s.
  std::pair<std::size_t, std::size_t> candidates(int slab, int) const override {
    const std::size_t end = std::min(std::size_t(slab) + 1, last_prefix_.size());
    const std::size_t first =
        std::lower_bound(last_prefix_.begin(), last_prefix_.begin() + end, std::uint32_t(slab)) -
        last_prefix_.begin();
    return buckets(first, end);
  }

 private:
  std::vector<std::uint32_t> last_prefix_;
};

// Passes 5-7's uniforms: the brick grid's layout and the perspective grid's slices.
void set_brick_grid_uniforms(const Program& p, const BrickGrid& bg, bool weights) {
  const PerspectiveGrid& g = bg.grid();
  p.use();
  glUniform2i(p.uniform("u_tiles"), bg.tiles_x(), bg.tiles_y());
  glUniform1i(p.uniform("u_slabs"), bg.slabs());
  glUniform1i(p.uniform("u_slab_slices"), bg.slab_slices());
  glUniform1i(p.uniform("u_max_level"), bg.max_level());
  glUniform2f(p.uniform("u_brick_tan"), float(g.u(g.columns() - 0.5)), float(g.v(-0.5)));
  glUniform2f(p.uniform("u_size"), float(g.columns()), float(g.rows()));
  glUniform1f(p.uniform("u_padded_k"), float(double(bg.slabs()) * bg.slab_slices()));
  const double delta = g.uniform_spacing();
  glUniform1f(p.uniform("u_z_near"), float(g.z_near()));
  glUniform1f(p.uniform("u_z_uniform"), float(g.z_uniform()));
  glUniform1f(p.uniform("u_delta"), float(delta));
  glUniform1f(p.uniform("u_k_uniform"),
              float(delta > 0.0 ? (g.z_uniform() - g.z_near()) / delta : 0.0));
  glUniform1f(p.uniform("u_log_ratio"), float(std::log(g.ratio())));
  glUniform1f(p.uniform("u_last_depth"), float(g.slice_depth(g.slices() - 1)));
  glUniform1f(p.uniform("u_lod_cells"), float(bg.particle_lod_cells()));
  glUniform1f(p.uniform("u_kappa"), float(g.kappa()));
  glUniform1i(p.uniform("u_weights"), int(weights));
}

}  // namespace

ResidentSlabsResult render_resident_bricks(RenderContext& rc, GpuNodeCache& cache,
                                           const Frame& frame, RenderStats& stats,
                                           std::size_t max_candidates) {
  ResidentSlabsResult result;
  const Camera& cam = frame.view.camera();
  result.image = Image(cam.width, cam.height, 4);
  const bool density = parts_have_density(*frame.world);
  cache.begin_frame();
  const ResidentParts resident = make_resident_parts(cache, frame, kMaxDispatchParticles);
  stats.stage_seconds["upload"] = cache.stats().upload_seconds;
  VolumePlacer placer(rc, frame, resident, cache.arena(), density);
  const VolumeFrame v = resolve_volume_frame(rc, placer, frame, density, stats);
  result.in_view = v.in_view;
  result.depth = v.depth;
  result.settings = v.settings;
  const RenderSettings& s = result.settings;

  if (!v.depth.empty && v.in_view > 0) {
    const auto t0 = Clock::now();
    const PerspectiveGrid grid(frame.view, v.depth.z_near, v.depth.z_far, 0, 0, v.depth.z_uniform);
    BrickGrid bg(grid, s.slab_slices, brick_grid_options(s));
    const bool denominator = (s.field.normalize || s.coverage) && v.weights;
    for (int pass = 5; pass < 8; ++pass)
      set_brick_grid_uniforms(placer.program(pass), bg, denominator);
    // Pass 5: the smallest h reaching each brick; the levels from them.
    const std::size_t bricks = std::size_t(bg.tile_count()) * bg.slabs();
    const Buffer& h_buf = rc.scratch("resident_brick_h_min", 4 * bricks);
    const std::uint32_t none = std::bit_cast<std::uint32_t>(std::numeric_limits<float>::infinity());
    glClearNamedBufferSubData(h_buf.id(), GL_R32UI, 0, GLsizeiptr(4 * bricks), GL_RED_INTEGER,
                              GL_UNSIGNED_INT, &none);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 2, h_buf.id());
    placer.run(5);
    std::vector<float> h_min(bricks);
    glGetNamedBufferSubData(h_buf.id(), 0, GLsizeiptr(4 * bricks), h_min.data());
    bg.set_brick_h_min(std::move(h_min));
    std::vector<GLint> levels(bricks);
    for (int sl = 0; sl < bg.slabs(); ++sl)
      for (int t = 0; t < bg.tile_count(); ++t)
        levels[std::size_t(sl) * bg.tile_count() + t] = bg.slab_levels(sl)[t];
    const Buffer& level_buf = rc.scratch("resident_brick_levels", 4 * bricks);
    glNamedBufferSubData(level_buf.id(), 0, GLsizeiptr(4 * bricks), levels.data());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 8, level_buf.id());
    // Pass 6: the entries per (class, first slab), and the particles interpolated somewhere.
    EntryArrays arrays(rc, kBrickClasses, std::size_t(bg.slabs()), max_candidates);
    arrays.bind_for_count();
    const Buffer& interpolated = rc.scratch("resident_brick_interpolated", 4);
    const std::uint32_t zero = 0;
    glNamedBufferSubData(interpolated.id(), 0, 4, &zero);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 9, interpolated.id());
    placer.run(6);
    const std::size_t total = arrays.read_counts();
    if (total > arrays.capacity())
      throw std::runtime_error("GL renderer: the adaptive grid's particle entries (" +
                               std::to_string(total) + ") exceed the candidate arrays (" +
                               std::to_string(arrays.capacity()) +
                               " particles, an SSBO block; use --grid full)");
    std::uint32_t lod_particles = 0;
    glGetNamedBufferSubData(interpolated.id(), 0, 4, &lod_particles);
    bg.set_interpolated_particles(lod_particles);
    // Pass 7: the entries in their places.
    if (arrays.bind_for_place()) {
      glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 8, level_buf.id());
      placer.run(7);
    }
    std::vector<std::unique_ptr<ResidentBrickClass>> classes;
    std::vector<SlabClass*> pointers;
    for (int c = 0; c < kBrickClasses; ++c) {
      if (arrays.begin(c).back() == 0) continue;
      classes.push_back(std::make_unique<ResidentBrickClass>(c, arrays));
      pointers.push_back(classes.back().get());
    }
    glFinish();
    stats.stage_seconds["bricks"] = seconds_since(t0);
    describe_brick_grid(bg, stats);
    result.image = march_bricks(rc, s, bg, pointers, v.weights, frame.clip(), cam, stats);
  }
  cache.end_frame();
  stats.extra["dispatches"] = placer.dispatches();
  record_cache_stats(cache, stats);
  return result;
}

}  // namespace sphstream::runtime::gl
