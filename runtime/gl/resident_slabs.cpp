// Volume-mode frames over resident parts (resident_slabs.h).
#include "runtime/gl/resident_slabs.h"

#include <algorithm>
#include <bit>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "runtime/core/perspective_grid.h"
#include "runtime/core/stage_timer.h"
#include "runtime/gl/resident_parts.h"
#include "runtime/gl/slab_march.h"
#include "runtime/gl/volume_placer.h"

namespace sphstream::runtime::gl {

namespace {

// A class's candidates as passes 3 and 4 placed them. Bucket b holds the supports whose front
// has b slice depths at or in front of it.
class ResidentSlabClass : public ResidentClass {
 public:
  ResidentSlabClass(int c, const EntryArrays& arrays, const std::vector<float>& depths)
      : ResidentClass(c / 2, c % 2 == 1, false, arrays, c), depths_(depths) {
    // The running maximum of the buckets' farthest support back.
    float back = 0.0f;
    for (std::size_t b = 0; b < arrays.buckets(); ++b) {
      if (arrays.count(c, b)) back = std::max(back, std::bit_cast<float>(arrays.maximum(c, b)));
      back_prefix_.push_back(back);
    }
  }
  std::pair<std::size_t, std::size_t> candidates(int ka, int kb) const override {
    // Buckets [0, kb] begin in front of slice kb; from the first whose farthest back is past
    // slice ka.
    const std::size_t end = std::min(std::size_t(kb) + 1, back_prefix_.size());
    const float za = depths_[2 * std::size_t(ka)];
    const std::size_t first =
        std::upper_bound(back_prefix_.begin(), back_prefix_.begin() + end, za) -
        back_prefix_.begin();
    return buckets(first, end);
  }

 private:
  std::vector<float> back_prefix_;
  const std::vector<float>& depths_;  // slice_depth_table
};

// The candidates of a group of slabs, placed by passes 3 and 4.
struct Candidates {
  std::vector<std::unique_ptr<ResidentSlabClass>> classes;
  std::size_t total = 0;
  std::size_t large = 0;
  std::vector<std::size_t> per_level;
};

class CandidatePlacer {
 public:
  CandidatePlacer(RenderContext& rc, VolumePlacer& placer, const PerspectiveGrid& grid,
                  const RenderSettings& s, bool weights, std::size_t max_candidates)
      : placer_(placer),
        depths_(slice_depth_table(grid)),
        arrays_(rc, kSlabClasses, depths_.size() / 2 + 1, max_candidates) {
    depth_buf_ = make_buffer(depths_.size() * sizeof(float), &rc.tally(), depths_.data());
    for (int pass = 3; pass < 5; ++pass) {
      const Program& p = placer.program(pass);
      p.use();
      glUniform1f(p.uniform("u_kappa"), float(grid.kappa()));
      glUniform1i(p.uniform("u_depths"), GLint(depths_.size() / 2));
      glUniform1f(p.uniform("u_max_cells"), float(s.resample_max_radius_cells));
      glUniform1i(p.uniform("u_weights"), int(weights));
    }
  }
  std::size_t capacity() const { return arrays_.capacity(); }

  // Pass 3 over slices [k_lo, k_hi]: the candidates' count.
  std::size_t count(int k_lo, int k_hi) {
    set_slices(3, k_lo, k_hi);
    arrays_.bind_for_count();
    placer_.run(3);
    return arrays_.read_counts();
  }

  // Pass 4 over the slices of the last count(): the candidates in their places.
  Candidates place(int k_lo, int k_hi) {
    Candidates out;
    out.per_level.assign(kMaxSlabLevel + 1, 0);
    if (arrays_.bind_for_place()) {
      set_slices(4, k_lo, k_hi);
      placer_.run(4);
    }
    for (int c = 0; c < kSlabClasses; ++c) {
      const std::size_t n = arrays_.begin(c).back();
      if (n == 0) continue;
      out.total += n;
      out.per_level[c / 2] += n;
      if (c % 2) out.large += n;
      out.classes.push_back(std::make_unique<ResidentSlabClass>(c, arrays_, depths_));
    }
    return out;
  }

 private:
  void set_slices(int pass, int k_lo, int k_hi) {
    const Program& p = placer_.program(pass);
    p.use();
    glUniform1i(p.uniform("u_k_lo"), k_lo);
    glUniform1i(p.uniform("u_k_hi"), k_hi);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 4, depth_buf_.id());
  }

  VolumePlacer& placer_;
  std::vector<float> depths_;
  EntryArrays arrays_;
  Buffer depth_buf_;
};

}  // namespace

ResidentSlabsResult render_resident_slabs(RenderContext& rc, GpuNodeCache& cache,
                                          const Frame& frame, RenderStats& stats,
                                          std::size_t max_candidates) {
  const WorldParticles& world = *frame.world;
  ResidentSlabsResult result;
  const Camera& cam = frame.view.camera();
  result.image = Image(cam.width, cam.height, 4);
  const bool density = parts_have_density(world);
  cache.begin_frame();
  const ResidentParts resident = make_resident_parts(cache, frame, kMaxDispatchParticles);
  stats.stage_seconds["upload"] = cache.stats().upload_seconds;
  VolumePlacer placer(rc, frame, resident, cache.arena(), density);
  VolumeFrame v = resolve_volume_frame(rc, placer, frame, density, stats);
  result.in_view = v.in_view;
  result.depth = v.depth;
  result.settings = v.settings;
  const DepthRange& depth = result.depth;
  const RenderSettings& s = result.settings;
  const bool weights = v.weights;
  auto t0 = Clock::now();

  if (!depth.empty && result.in_view > 0) {
    const PerspectiveGrid grid(frame.view, depth.z_near, depth.z_far, 0, 0, depth.z_uniform);
    SlabMarch march = plan_slabs(rc, grid, s, stats);
    const int S = march.slab_slices, halo = march.halo, slabs = march.slabs();
    const bool denominator = (s.field.normalize || s.coverage) && weights;
    SlabCaster caster(rc, s, grid, s.field.normalize && weights, s.coverage && denominator);
    CandidatePlacer candidates(rc, placer, grid, s, denominator, max_candidates);
    double sort_s = 0.0;
    std::size_t groups = 0, large = 0;
    std::vector<std::size_t> per_level(kMaxSlabLevel + 1, 0);
    // Groups of slabs whose candidates fit the arrays: all of them, else halved until they do.
    auto last_slice = [&](int slab) { return std::min((slab + 1) * S + halo, grid.slices()) - 1; };
    bool done = false;
    for (int first = 0; first < slabs && !done;) {
      t0 = Clock::now();
      int last = slabs - 1;
      std::size_t total = candidates.count(first * S, last_slice(last));
      while (total > candidates.capacity() && last > first) {
        last = first + (last - first) / 2;
        total = candidates.count(first * S, last_slice(last));
      }
      if (total > candidates.capacity())
        throw std::runtime_error("GL renderer: the candidates of one slab (" +
                                 std::to_string(total) + ") exceed the candidate arrays (" +
                                 std::to_string(candidates.capacity()) +
                                 " particles, an SSBO block)");
      Candidates group = candidates.place(first * S, last_slice(last));
      ++groups;
      large += group.large;
      for (int l = 0; l <= kMaxSlabLevel; ++l) per_level[l] += group.per_level[l];
      std::vector<SlabClass*> classes;
      for (const auto& c : group.classes) classes.push_back(c.get());
      SlabResampler resampler(rc, s, weights, frame.clip(), grid, classes, S + halo);
      glFinish();
      sort_s += seconds_since(t0);
      for (int slab = first; slab <= last && !done; ++slab)
        done = !march.march(resampler, caster, slab, stats);
      first = last + 1;
    }
    rc.egl().check("resident slab rendering");
    t0 = Clock::now();
    caster.read(result.image);
    stats.stage_seconds["readback"] = seconds_since(t0);
    stats.stage_seconds["sort"] = sort_s;
    stats.stage_seconds["resample"] = march.resample_seconds;
    stats.stage_seconds["raycast"] = march.raycast_seconds;
    stats.extra["slab_groups"] = groups;
    stats.extra["large_particles"] = large;
    stats.extra["lod_particles"] = per_level;  // candidates placed per level of detail
  }
  cache.end_frame();
  stats.extra["dispatches"] = placer.dispatches();
  record_cache_stats(cache, stats);
  return result;
}

}  // namespace sphstream::runtime::gl
