// Column frames over resident parts (resident_column.h).
#include "runtime/gl/resident_column.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "runtime/core/column_lod_error.h"
#include "runtime/core/stage_timer.h"
#include "runtime/gl/column_levels.h"
#include "runtime/gl/resident_parts.h"
#include "runtime/gl/volume_uniforms.h"

namespace sphstream::runtime::gl {

namespace {

constexpr int kBuckets = 64;  // column_place.comp: 2 · kMaxLevels

class Placer {
 public:
  Placer(RenderContext& rc, const Frame& frame) {
    const ViewTransform& view = frame.view;
    const Camera& cam = frame.view.camera();
    const double tx = view.tan_half_fov_y() * view.aspect(), ty = view.tan_half_fov_y();
    const ColumnLevelRule rule = column_level_rule(frame);
    const ClipBox& box = frame.clip();
    float radius[32] = {}, sine2[32] = {};
    for (int l = 0; l <= rule.max_level; ++l) {
      radius[l] = float(rule.radius[l]);
      sine2[l] = float(rule.sine2[l]);
    }
    std::array<float, 257> eps2{};
    float inv_step = 0.0f;
    if (rule.r_max > 0.0) {
      const ColumnLodError error(frame.settings.kernel, rule.r_max);
      for (int k = 0; k < 257; ++k) eps2[k] = float(error.eps2(rule.r_max * k / 256.0));
      inv_step = float(256.0 / rule.r_max);
    }
    for (int pass = 0; pass < 3; ++pass) {
      programs_[pass] =
          &rc.programs().get({"column_place.comp"}, "#define PASS " + std::to_string(pass) + "\n");
      const Program& p = *programs_[pass];
      p.use();
      set_view_uniforms(p, view);
      glUniform2f(p.uniform("u_size"), float(cam.width), float(cam.height));
      glUniform2f(p.uniform("u_slope"), float(0.5 * cam.width / tx), float(0.5 * cam.height / ty));
      glUniform1f(p.uniform("u_kappa"), float(view.pixel_angle()));
      glUniform1f(p.uniform("u_min_h_cells"), float(frame.settings.min_h_cells));
      glUniform1f(p.uniform("u_near_ratio"), 1e-6f);
      set_clip_box_uniforms(p, box);
      glUniform1f(p.uniform("u_r_max"), float(rule.r_max));
      glUniform1i(p.uniform("u_max_level"), rule.max_level);
      glUniform1fv(p.uniform("u_radius"), 32, radius);
      glUniform1fv(p.uniform("u_sine2"), 32, sine2);
      glUniform1fv(p.uniform("u_eps2"), 257, eps2.data());
      glUniform1f(p.uniform("u_eps_inv_step"), inv_step);
    }
  }

  void set_depth(const DepthRange& d) {
    for (int pass = 1; pass < 3; ++pass) {
      programs_[pass]->use();
      glUniform2f(programs_[pass]->uniform("u_depth"), float(d.z_near), float(d.z_far));
    }
  }

  // Pass `pass` over the part's dispatches; pass 1 writes its work groups' figures into
  // Partials from 0 on.
  void run(int pass, const RangePart& part, const GpuArena& arena) {
    dispatches_ += dispatch_ranges(*programs_[pass], part, arena);
  }
  std::size_t dispatches() const { return dispatches_; }

 private:
  const Program* programs_[3];
  std::size_t dispatches_ = 0;
};

}  // namespace

ResidentColumnResult render_resident_column(RenderContext& rc, GpuNodeCache& cache,
                                            const Frame& frame, RenderStats& stats,
                                            std::size_t part_size) {
  ResidentColumnResult result;
  cache.begin_frame();
  const std::size_t cap = std::clamp<std::size_t>(part_size, 64, kMaxDispatchParticles);
  const ResidentParts resident = make_resident_parts(cache, frame, cap);
  const std::vector<RangePart>& parts = resident.parts;
  stats.stage_seconds["upload"] = cache.stats().upload_seconds;
  bind_range_table(rc, resident, 4);
  Placer placer(rc, frame);

  // Pass 0: the depth range (depth_fit.h's, in float), then the user's near and far over it.
  auto t0 = Clock::now();
  const std::uint32_t depth_init[3] = {
      std::bit_cast<std::uint32_t>(std::numeric_limits<float>::infinity()), 0u, 0u};
  const Buffer& depth_buf = rc.scratch("resident_depth", sizeof depth_init);
  glNamedBufferSubData(depth_buf.id(), 0, sizeof depth_init, depth_init);
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 3, depth_buf.id());
  for (const RangePart& part : parts) placer.run(0, part, cache.arena());
  glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
  std::uint32_t depth_bits[3];
  glGetNamedBufferSubData(depth_buf.id(), 0, sizeof depth_bits, depth_bits);
  DepthRange depth;
  result.in_view = depth_bits[2];
  if (result.in_view > 0) {
    depth.z_near = std::bit_cast<float>(depth_bits[0]);
    depth.z_far = std::bit_cast<float>(depth_bits[1]);
    depth.empty = !(depth.z_far > 0.0);
  }
  depth = with_user_depth(depth, frame.depth.z_near, frame.depth.z_far, result.in_view);
  result.depth = depth;
  stats.particles_in_view = result.in_view;
  stats.stage_seconds["depth"] = seconds_since(t0);
  const Frame fitted{frame.view, frame.particles, depth, frame.settings, frame.world, false};

  ColumnPartTotals totals;
  ColumnLevels levels(rc, fitted);
  if (!depth.empty && result.in_view > 0) {
    placer.set_depth(depth);
    const Buffer& buckets = rc.scratch("resident_buckets", kBuckets * sizeof(std::uint32_t));
    std::size_t max_groups = 0;
    for (const RangePart& part : parts) max_groups = std::max(max_groups, part.groups);
    const Buffer& partials = rc.scratch("resident_partials", 8 * max_groups);
    const Buffer& out_pos = rc.scratch("resident_pos_h", 16 * cap);
    const Buffer& out_box = rc.scratch("resident_box", 16 * cap);
    const Buffer& out_q = rc.scratch("resident_q", 4 * cap);
    double prepare = 0.0, splat = 0.0;
    std::vector<std::uint32_t> counts(kBuckets), group_figures;
    std::vector<std::size_t> bucket_begin;
    for (const RangePart& part : parts) {
      t0 = Clock::now();
      // Pass 1: counts per bucket and the work groups' figures.
      const std::uint32_t zero = 0;
      glClearNamedBufferSubData(buckets.id(), GL_R32UI, 0, kBuckets * sizeof(std::uint32_t),
                                GL_RED_INTEGER, GL_UNSIGNED_INT, &zero);
      glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 2, buckets.id());
      glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 3, partials.id());
      placer.run(1, part, cache.arena());
      const std::size_t groups = part.groups;
      glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
      glGetNamedBufferSubData(buckets.id(), 0, kBuckets * sizeof(std::uint32_t), counts.data());
      group_figures.resize(2 * groups);
      glGetNamedBufferSubData(partials.id(), 0, GLsizeiptr(8 * groups), group_figures.data());
      std::uint64_t pairs = 0;
      double error2 = 0.0;
      for (std::size_t g = 0; g < groups; ++g) {
        pairs += group_figures[2 * g];
        error2 += double(std::bit_cast<float>(group_figures[2 * g + 1]));
      }
      int used = 0;
      for (int b = 0; b < kBuckets; ++b)
        if (counts[b]) used = b / 2 + 1;
      // Each bucket's first place (its cursor for pass 2 starts there).
      bucket_begin.assign(2 * std::max(used, 1) + 1, 0);
      std::vector<std::uint32_t> cursor(kBuckets, 0);
      for (int b = 0; b < 2 * used; ++b) {
        cursor[b] = std::uint32_t(bucket_begin[b]);
        bucket_begin[b + 1] = bucket_begin[b] + counts[b];
      }
      totals.add(bucket_begin, pairs, error2);
      if (used == 0) {
        prepare += seconds_since(t0);
        continue;
      }
      glNamedBufferSubData(buckets.id(), 0, kBuckets * sizeof(std::uint32_t), cursor.data());
      // The last part's draws read these arrays: its reads end before the writes begin.
      glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
      glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 5, out_pos.id());
      glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 6, out_box.id());
      glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 7, out_q.id());
      placer.run(2, part, cache.arena());
      glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
      prepare += seconds_since(t0);

      t0 = Clock::now();
      glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 0, out_pos.id());
      glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 1, out_box.id());
      glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 2, out_q.id());
      levels.draw(used, bucket_begin, 0, bucket_begin.back(), 0, 0);
      splat += seconds_since(t0);
    }
    stats.stage_seconds["prepare"] = prepare;
    stats.stage_seconds["splat"] = splat;
  }
  result.image = levels.finish([&](int l) { return totals.used_from(l); }, stats);
  cache.end_frame();

  totals.record(stats);
  stats.extra["dispatches"] = placer.dispatches();
  stats.extra["lod_error_estimate"] =
      column_lod_error_estimate(totals.lod_error2, fitted, result.image);
  record_cache_stats(cache, stats);
  return result;
}

}  // namespace sphstream::runtime::gl
