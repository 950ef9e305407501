// The volume modes' compute passes over resident parts and the frame they resolve
// (volume_placer.h).
#include "runtime/gl/volume_placer.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "runtime/core/line_integral.h"
#include "runtime/core/stage_timer.h"
#include "runtime/core/transfer_function.h"
#include "runtime/gl/volume_uniforms.h"

namespace sphstream::runtime::gl {

namespace {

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

}  // namespace

VolumePlacer::VolumePlacer(RenderContext& rc, const Frame& frame, const ResidentParts& parts,
                           const GpuArena& arena, bool density)
    : parts_(parts), arena_(arena), table_(bind_range_table(rc, parts, 3)) {
  for (int pass = 0; pass < kPasses; ++pass) {
    const std::string defines = "#define PASS " + std::to_string(pass) + "\n#define ATOMIC_FLOAT " +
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

void VolumePlacer::run(int pass) {
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 3, table_.id());
  for (const RangePart& part : parts_.parts)
    dispatches_ += dispatch_ranges(*programs_[pass], part, arena_);
  glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT | GL_BUFFER_UPDATE_BARRIER_BIT);
}

bool parts_have_density(const WorldParticles& world) {
  bool density = false;
  for (std::size_t k = 0; k < world.parts(); ++k)
    if (world.part(k).size() > 0) density = world.part(k).has_density();
  return density;
}

VolumeFrame resolve_volume_frame(RenderContext& rc, VolumePlacer& placer, const Frame& frame,
                                 bool density, RenderStats& stats) {
  const auto t0 = Clock::now();
  VolumeFrame v;
  Figures f{};
  v.depth = fit_depth(rc, placer, frame, f);
  v.in_view = f.kept;
  v.depth = with_user_depth(v.depth, frame.depth.z_near, frame.depth.z_far, v.in_view);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const bool valued = density && f.kept > 0;
  const FieldSpec& field = frame.settings.field;
  v.weights = density && (field.weights || field.normalize);
  FrameFigures figures{f.kept, v.weights && f.kept > 0, valued ? from_key(f.value_lo_key) : nan,
                       valued ? from_key(f.value_hi_key) : nan, nullptr};
  if (v.weights)
    figures.opacity_length = [&](const RenderSettings& s) {
      return opacity_length(rc, placer, f, s);
    };
  v.settings = resolve_settings(frame.settings, figures, v.depth);
  stats.particles_in_view = v.in_view;
  stats.stage_seconds["depth"] = seconds_since(t0);
  return v;
}

EntryArrays::EntryArrays(RenderContext& rc, int classes, std::size_t buckets,
                         std::size_t max_candidates)
    : rc_(rc),
      classes_(classes),
      buckets_(buckets),
      entries_(std::size_t(classes) * buckets),
      base_(classes),
      begin_(classes) {
  GLint align = 16;
  glGetIntegerv(GL_SHADER_STORAGE_BUFFER_OFFSET_ALIGNMENT, &align);
  align_ = std::max<std::size_t>(1, std::size_t(std::max(align, 8)) / 8);
  max_block_ = std::size_t(std::max(rc.max_ssbo_block(), 0));
  capacity_ = max_block_ / 16;
  if (max_candidates > 0) capacity_ = std::min(capacity_, max_candidates);
}

void EntryArrays::bind_for_count() {
  const Buffer& counts = rc_.scratch("resident_entry_counts", 4 * entries_);
  const Buffer& maxima = rc_.scratch("resident_entry_maxima", 4 * entries_);
  const std::uint32_t zero = 0;
  glClearNamedBufferSubData(counts.id(), GL_R32UI, 0, GLsizeiptr(4 * entries_), GL_RED_INTEGER,
                            GL_UNSIGNED_INT, &zero);
  glClearNamedBufferSubData(maxima.id(), GL_R32UI, 0, GLsizeiptr(4 * entries_), GL_RED_INTEGER,
                            GL_UNSIGNED_INT, &zero);
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 2, counts.id());
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 5, maxima.id());
}

std::size_t EntryArrays::read_counts() {
  counts_.resize(entries_);
  maxima_.resize(entries_);
  glGetNamedBufferSubData(rc_.scratch("resident_entry_counts", 4 * entries_).id(), 0,
                          GLsizeiptr(4 * entries_), counts_.data());
  glGetNamedBufferSubData(rc_.scratch("resident_entry_maxima", 4 * entries_).id(), 0,
                          GLsizeiptr(4 * entries_), maxima_.data());
  std::size_t total = 0;
  for (const std::uint32_t c : counts_) total += c;
  return total;
}

bool EntryArrays::bind_for_place() {
  std::vector<std::uint32_t> cursor(entries_);
  std::size_t total = 0;
  for (int c = 0; c < classes_; ++c) {
    base_[c] = total;
    std::vector<std::size_t>& begin = begin_[c];
    begin.assign(buckets_ + 1, 0);
    for (std::size_t b = 0; b < buckets_; ++b) {
      cursor[c * buckets_ + b] = std::uint32_t(total + begin[b]);
      begin[b + 1] = begin[b] + counts_[c * buckets_ + b];
    }
    total += begin[buckets_];
  }
  const Buffer& cursors = rc_.scratch("resident_entry_counts", 4 * entries_);
  glNamedBufferSubData(cursors.id(), 0, GLsizeiptr(4 * entries_), cursor.data());
  pos_ = &rc_.scratch("resident_entry_pos_h", 16 * std::max<std::size_t>(total, 1));
  weights_ = &rc_.scratch("resident_entry_weights", 8 * std::max<std::size_t>(total, 1));
  if (total == 0) return false;
  // The last placement's reads (a group of slabs resampled) end before these writes begin.
  glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 2, cursors.id());
  glBindBufferRange(GL_SHADER_STORAGE_BUFFER, 6, pos_->id(), 0, GLsizeiptr(16 * total));
  glBindBufferRange(GL_SHADER_STORAGE_BUFFER, 7, weights_->id(), 0, GLsizeiptr(8 * total));
  return true;
}

ResidentClass::ResidentClass(int level, bool large, bool lod, const EntryArrays& arrays, int c)
    : SlabClass(level, large, lod),
      base_(arrays.base(c)),
      begin_(arrays.begin(c)),
      pos_(arrays.pos_h()),
      weights_(arrays.weights()),
      align_(arrays.align()),
      capacity_(std::min(large ? std::size_t(65535) : kMaxDispatchParticles,
                         arrays.max_block() / 16 - arrays.align())) {}

std::size_t ResidentClass::bind(std::size_t a, std::size_t b) {
  const std::size_t g = base_ + a, from = g - g % align_, n = b - a + (g - from);
  glBindBufferRange(GL_SHADER_STORAGE_BUFFER, 0, pos_.id(), GLintptr(16 * from),
                    GLsizeiptr(16 * n));
  glBindBufferRange(GL_SHADER_STORAGE_BUFFER, 1, weights_.id(), GLintptr(8 * from),
                    GLsizeiptr(8 * n));
  return g - from;
}

}  // namespace sphstream::runtime::gl
