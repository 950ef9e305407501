// Volume-mode frames over resident parts (resident_slabs.h).
#include "runtime/gl/resident_slabs.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "runtime/core/line_integral.h"
#include "runtime/core/opacity_length.h"
#include "runtime/core/perspective_grid.h"
#include "runtime/core/stage_timer.h"
#include "runtime/core/transfer_function.h"
#include "runtime/gl/resident_parts.h"
#include "runtime/gl/slab_march.h"
#include "runtime/gl/volume_uniforms.h"

namespace sphstream::runtime::gl {

namespace {

// One work group count's worth of particles: the most one dispatch takes.
constexpr std::size_t kMaxDispatch = std::size_t(65535) * 64;

// volume_place.comp's order-preserving key of a float, and back.
constexpr std::uint32_t okey(float f) {
  const std::uint32_t b = std::bit_cast<std::uint32_t>(f);
  return (b & 0x80000000u) ? ~b : b | 0x80000000u;
}
float from_key(std::uint32_t k) {
  return std::bit_cast<float>((k & 0x80000000u) ? k & 0x7fffffffu : ~k);
}
constexpr float kInf = std::numeric_limits<float>::infinity();

// volume_place.comp's Figures, as pass 0 finds them.
struct Figures {
  std::uint32_t near_bits, far_bits, front_key, kept, value_lo_key, value_hi_key;
  std::uint32_t u0_key, u1_key, v0_key, v1_key, front_kept;
};

class VolumePlacer {
 public:
  VolumePlacer(RenderContext& rc, const Frame& frame, const ResidentParts& parts,
               const GpuArena& arena, bool density)
      : parts_(parts), arena_(arena), table_(bind_range_table(rc, parts, 3)) {
    for (int pass = 0; pass < 5; ++pass) {
      std::string defines = "#define PASS " + std::to_string(pass) + "\n#define ATOMIC_FLOAT " +
                            std::to_string(int(rc.atomic_float())) + "\n";
      programs_[pass] = &rc.programs().get({"volume_place.comp"}, defines);
      const Program& p = *programs_[pass];
      p.use();
      set_view_uniforms(p, frame.view);
      set_clip_box_uniforms(p, frame.clip());
      glUniform1i(p.uniform("u_density"), int(density));
      glUniform1f(p.uniform("u_min_h_cells"), float(frame.settings.min_h_cells));
    }
  }
  const Program& program(int pass) const { return *programs_[pass]; }
  // The range table at binding 3 (the resampler's denominator takes it between passes).
  void run(int pass) {
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 3, table_.id());
    for (const RangePart& part : parts_.parts)
      dispatches_ += dispatch_ranges(*programs_[pass], part, arena_);
    glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT | GL_BUFFER_UPDATE_BARRIER_BIT);
  }
  std::size_t dispatches() const { return dispatches_; }

 private:
  const ResidentParts& parts_;
  const GpuArena& arena_;
  const Buffer& table_;
  const Program* programs_[5];
  std::size_t dispatches_ = 0;
};

// Pass 0, then the uniform slices' fixed point (pass 1) as depth_fit.h makes it.
DepthRange fit_depth(RenderContext& rc, VolumePlacer& placer, const Frame& frame, Figures& f) {
  const Figures init{std::bit_cast<std::uint32_t>(kInf),
                     0u,
                     okey(kInf),
                     0u,
                     okey(kInf),
                     okey(-kInf),
                     okey(kInf),
                     okey(-kInf),
                     okey(kInf),
                     okey(-kInf),
                     0u};
  const Buffer& buf = rc.scratch("resident_figures", sizeof(Figures));
  glNamedBufferSubData(buf.id(), 0, sizeof init, &init);
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 2, buf.id());
  const double kappa = frame.view.pixel_angle();
  const Program& p0 = placer.program(0);
  p0.use();
  glUniform1f(p0.uniform("u_kappa"), float(kappa));
  glUniform1f(p0.uniform("u_near_ratio"), 1e-6f);
  placer.run(0);
  glGetNamedBufferSubData(buf.id(), 0, sizeof f, &f);
  DepthRange depth;
  if (f.kept == 0) return depth;
  depth.z_near = std::bit_cast<float>(f.near_bits);
  depth.z_far = std::bit_cast<float>(f.far_bits);
  depth.empty = !(depth.z_far > 0.0);
  if (depth.empty || !(from_key(f.front_key) <= 0.0f)) return depth;
  // Smallest h of the supports reaching in front of z_c, for a shrinking z_c.
  const Program& p1 = placer.program(1);
  auto h_min_before = [&](double z_c) {
    const std::uint32_t none = std::bit_cast<std::uint32_t>(kInf);
    glNamedBufferSubData(buf.id(), 0, 4, &none);
    p1.use();
    glUniform1f(p1.uniform("u_zc"), float(z_c));
    placer.run(1);
    std::uint32_t bits = 0;
    glGetNamedBufferSubData(buf.id(), 0, 4, &bits);
    return double(std::bit_cast<float>(bits));
  };
  const double z_c = uniform_slices_end(depth.z_far, kappa, h_min_before);
  if (z_c > depth.z_near) depth.z_uniform = z_c;
  return depth;
}

// Pass 2: max_opacity_length (opacity_length.cpp) of settings `s`.
double opacity_length(RenderContext& rc, VolumePlacer& placer, const Figures& f,
                      const RenderSettings& s) {
  if (f.front_kept == 0) return std::numeric_limits<double>::quiet_NaN();
  constexpr double kParticlesPerBin = 256.0;  // opacity_length.cpp's
  const int bins = std::clamp(int(std::sqrt(double(f.front_kept) / kParticlesPerBin)), 1, 64);
  const float u0 = from_key(f.u0_key), u1 = from_key(f.u1_key);
  const float v0 = from_key(f.v0_key), v1 = from_key(f.v1_key);
  const std::size_t n = std::size_t(bins) * bins;
  const Buffer& buf = rc.scratch("resident_opacity_bins", 4 * 64 * 64);
  const float zero = 0.0f;
  glClearNamedBufferSubData(buf.id(), GL_R32F, 0, GLsizeiptr(4 * n), GL_RED, GL_FLOAT, &zero);
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 2, buf.id());
  const std::vector<float> baked = TransferFunction::from_spec(s.tf).bake();
  Texture tf = make_texture_1d(GL_RGBA32F, TransferFunction::kBakedSize, GL_RGBA, baked.data(),
                               &rc.tally(), 16);
  const Program& p = placer.program(2);
  p.use();
  set_tf_uniforms(p, s);
  glBindTextureUnit(0, tf.id());
  glUniform4f(p.uniform("u_extent"), u0, u1, v0, v1);
  glUniform2f(p.uniform("u_bin_size"), (u1 - u0) / float(bins), (v1 - v0) / float(bins));
  glUniform1i(p.uniform("u_bins"), bins);
  glUniform1f(p.uniform("u_f0"), float(LineIntegralTable::get(s.kernel).full(0.0)));
  placer.run(2);
  std::vector<float> total(n);
  glGetNamedBufferSubData(buf.id(), 0, GLsizeiptr(4 * n), total.data());
  // The inner bins, as opacity_length.cpp takes them.
  const int edge = bins >= 3 ? 1 : 0;
  double densest = 0.0;
  for (int j = edge; j < bins - edge; ++j)
    for (int i = edge; i < bins - edge; ++i)
      densest = std::max(densest, double(total[std::size_t(j) * bins + i]));
  return densest;
}

// A class's candidates as passes 3 and 4 placed them: its buckets' ranges in the frame's
// candidate arrays, from `base` on.
class ResidentSlabClass : public SlabClass {
 public:
  ResidentSlabClass(int level, bool large, std::size_t base, std::vector<std::size_t> begin,
                    std::vector<float> back_prefix, const std::vector<float>& depths,
                    const Buffer& pos, const Buffer& weights, std::size_t align,
                    std::size_t max_block)
      : SlabClass(level, large),
        base_(base),
        begin_(std::move(begin)),
        back_prefix_(std::move(back_prefix)),
        depths_(depths),
        pos_(pos),
        weights_(weights),
        align_(align),
        capacity_(std::min(large ? std::size_t(65535) : kMaxDispatch, max_block / 16 - align)) {}
  std::size_t size() const override { return begin_.back(); }
  std::pair<std::size_t, std::size_t> candidates(int ka, int kb) const override {
    // Bucket b holds the supports whose front has b slice depths at or in front of it: those of
    // buckets [0, kb] begin in front of slice kb.
    const std::size_t buckets = back_prefix_.size();
    const std::size_t end = std::min(std::size_t(kb) + 1, buckets);
    const float za = depths_[2 * std::size_t(ka)];
    const std::size_t first =
        std::upper_bound(back_prefix_.begin(), back_prefix_.begin() + end, za) -
        back_prefix_.begin();
    return {begin_[first], std::max(begin_[first], begin_[end])};
  }
  std::size_t capacity() const override { return capacity_; }
  std::size_t bind(std::size_t a, std::size_t b) override {
    const std::size_t g = base_ + a, from = g - g % align_, n = b - a + (g - from);
    glBindBufferRange(GL_SHADER_STORAGE_BUFFER, 0, pos_.id(), GLintptr(16 * from),
                      GLsizeiptr(16 * n));
    glBindBufferRange(GL_SHADER_STORAGE_BUFFER, 1, weights_.id(), GLintptr(8 * from),
                      GLsizeiptr(8 * n));
    return g - from;
  }

 private:
  std::size_t base_;
  std::vector<std::size_t> begin_;    // per bucket, and its end: relative to base_
  std::vector<float> back_prefix_;    // running maximum of the buckets' farthest support back
  const std::vector<float>& depths_;  // slice_depth_table
  const Buffer& pos_;
  const Buffer& weights_;
  std::size_t align_, capacity_;
};

// The candidates of slices [k_lo, k_hi] of the frame's parts, placed by passes 3 and 4.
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
      : rc_(rc), placer_(placer), depths_(slice_depth_table(grid)) {
    depth_count_ = int(depths_.size() / 2);
    entries_ = std::size_t(kSlabClasses) * (depth_count_ + 1);
    depth_buf_ = make_buffer(depths_.size() * sizeof(float), &rc.tally(), depths_.data());
    for (int pass = 3; pass < 5; ++pass) {
      const Program& p = placer.program(pass);
      p.use();
      glUniform1f(p.uniform("u_kappa"), float(grid.kappa()));
      glUniform1i(p.uniform("u_depths"), depth_count_);
      glUniform1f(p.uniform("u_max_cells"), float(s.resample_max_radius_cells));
      glUniform1i(p.uniform("u_weights"), int(weights));
    }
    GLint align = 16;
    glGetIntegerv(GL_SHADER_STORAGE_BUFFER_OFFSET_ALIGNMENT, &align);
    align_ = std::max<std::size_t>(1, std::size_t(std::max(align, 8)) / 8);
    max_block_ = std::size_t(std::max(rc.max_ssbo_block(), 0));
    capacity_ = max_block_ / 16;
    if (max_candidates > 0) capacity_ = std::min(capacity_, max_candidates);
  }
  // The most candidates the arrays take: one SSBO block of positions, or fewer.
  std::size_t capacity() const { return capacity_; }

  // Pass 3 over slices [k_lo, k_hi]: the candidates' count (total of counts_).
  std::size_t count(int k_lo, int k_hi) {
    set_slices(3, k_lo, k_hi);
    const Buffer& counts = rc_.scratch("resident_slab_counts", 4 * entries_);
    const Buffer& backs = rc_.scratch("resident_slab_backs", 4 * entries_);
    const std::uint32_t zero = 0;
    glClearNamedBufferSubData(counts.id(), GL_R32UI, 0, GLsizeiptr(4 * entries_), GL_RED_INTEGER,
                              GL_UNSIGNED_INT, &zero);
    glClearNamedBufferSubData(backs.id(), GL_R32UI, 0, GLsizeiptr(4 * entries_), GL_RED_INTEGER,
                              GL_UNSIGNED_INT, &zero);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 2, counts.id());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 5, backs.id());
    placer_.run(3);
    counts_.resize(entries_);
    backs_.resize(entries_);
    glGetNamedBufferSubData(counts.id(), 0, GLsizeiptr(4 * entries_), counts_.data());
    glGetNamedBufferSubData(backs.id(), 0, GLsizeiptr(4 * entries_), backs_.data());
    std::size_t total = 0;
    for (std::uint32_t c : counts_) total += c;
    return total;
  }

  // Pass 4 over the slices of the last count(): the candidates in their places.
  Candidates place(int k_lo, int k_hi) {
    Candidates out;
    out.per_level.assign(kMaxSlabLevel + 1, 0);
    const std::size_t buckets = std::size_t(depth_count_) + 1;
    std::vector<std::uint32_t> cursor(entries_);
    std::size_t base = 0;
    struct Layout {
      std::size_t base;
      std::vector<std::size_t> begin;
      std::vector<float> back_prefix;
    };
    std::vector<Layout> layouts(kSlabClasses);
    for (int c = 0; c < kSlabClasses; ++c) {
      Layout& l = layouts[c];
      l.base = base;
      l.begin.assign(buckets + 1, 0);
      l.back_prefix.assign(buckets, 0.0f);
      float back = 0.0f;
      for (std::size_t b = 0; b < buckets; ++b) {
        const std::size_t e = std::size_t(c) * buckets + b;
        cursor[e] = std::uint32_t(base + l.begin[b]);
        l.begin[b + 1] = l.begin[b] + counts_[e];
        if (counts_[e]) back = std::max(back, std::bit_cast<float>(backs_[e]));
        l.back_prefix[b] = back;
      }
      base += l.begin[buckets];
    }
    out.total = base;
    const Buffer& cursors = rc_.scratch("resident_slab_counts", 4 * entries_);
    glNamedBufferSubData(cursors.id(), 0, GLsizeiptr(4 * entries_), cursor.data());
    pos_ = &rc_.scratch("resident_slab_pos_h", 16 * std::max<std::size_t>(base, 1));
    weights_ = &rc_.scratch("resident_slab_weights", 8 * std::max<std::size_t>(base, 1));
    if (base > 0) {
      set_slices(4, k_lo, k_hi);
      // The last group's resampling reads these arrays: its reads end before the writes begin.
      glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
      glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 2, cursors.id());
      glBindBufferRange(GL_SHADER_STORAGE_BUFFER, 6, pos_->id(), 0, GLsizeiptr(16 * base));
      glBindBufferRange(GL_SHADER_STORAGE_BUFFER, 7, weights_->id(), 0, GLsizeiptr(8 * base));
      placer_.run(4);
    }
    for (int c = 0; c < kSlabClasses; ++c) {
      Layout& l = layouts[c];
      const std::size_t n = l.begin.back();
      if (n == 0) continue;
      out.per_level[c / 2] += n;
      if (c % 2) out.large += n;
      out.classes.push_back(std::make_unique<ResidentSlabClass>(
          c / 2, c % 2 == 1, l.base, std::move(l.begin), std::move(l.back_prefix), depths_, *pos_,
          *weights_, align_, max_block_));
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

  RenderContext& rc_;
  VolumePlacer& placer_;
  std::vector<float> depths_;
  int depth_count_ = 0;
  std::size_t entries_ = 0, align_ = 1, max_block_ = 0, capacity_ = 0;
  Buffer depth_buf_;
  std::vector<std::uint32_t> counts_, backs_;
  const Buffer* pos_ = nullptr;
  const Buffer* weights_ = nullptr;
};

}  // namespace

ResidentSlabsResult render_resident_slabs(RenderContext& rc, GpuNodeCache& cache,
                                          const Frame& frame, RenderStats& stats,
                                          std::size_t max_candidates) {
  const WorldParticles& world = *frame.world;
  ResidentSlabsResult result;
  const Camera& cam = frame.view.camera();
  result.image = Image(cam.width, cam.height, 4);
  bool density = false;
  for (std::size_t k = 0; k < world.parts(); ++k)
    if (world.part(k).size() > 0) density = world.part(k).has_density();
  cache.begin_frame();
  const ResidentParts resident = make_resident_parts(cache, frame, kMaxDispatch);
  stats.stage_seconds["upload"] = cache.stats().upload_seconds;
  VolumePlacer placer(rc, frame, resident, cache.arena(), density);

  // The depth range and the settings, from the passes' figures.
  auto t0 = Clock::now();
  Figures f{};
  DepthRange depth = fit_depth(rc, placer, frame, f);
  result.in_view = f.kept;
  depth = with_user_depth(depth, frame.depth.z_near, frame.depth.z_far, result.in_view);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const bool valued = density && f.kept > 0;
  const FieldSpec& field = frame.settings.field;
  const bool weights = density && (field.weights || field.normalize);
  FrameFigures figures{f.kept, weights && f.kept > 0, valued ? from_key(f.value_lo_key) : nan,
                       valued ? from_key(f.value_hi_key) : nan, nullptr};
  if (weights)
    figures.opacity_length = [&](const RenderSettings& s) {
      return opacity_length(rc, placer, f, s);
    };
  result.settings = resolve_settings(frame.settings, figures, depth);
  result.depth = depth;
  const RenderSettings& s = result.settings;
  stats.particles_in_view = result.in_view;
  stats.stage_seconds["depth"] = seconds_since(t0);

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
