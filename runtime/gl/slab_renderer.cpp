// Slab pipeline: candidate selection, GPU resampling and ray casting (see slab_renderer.h).
#include "runtime/gl/slab_renderer.h"

#include <glm/glm.hpp>

#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>

#include "runtime/core/stage_timer.h"
#include "runtime/core/transfer_function.h"
#include "runtime/gl/particle_window.h"
#include "runtime/gl/volume_uniforms.h"

namespace sphstream::runtime::gl {

namespace {

// Particles whose support meets [z_near, z_last], sorted by the front of their support.
struct SlabParticles {
  std::vector<float> pos_h;    // 4 per particle: view x, y, z, h_eff (widened with the grid's κ)
  std::vector<float> weights;  // 2 per particle: q, w (w = 0 unless normalising or coverage)
  std::vector<double> zmin;    // z − 2h_eff, ascending
  std::vector<double> zmax_prefix;  // running maximum of z + 2h_eff
  std::size_t size() const { return zmin.size(); }

  // [lo, hi): every particle whose support overlaps (za, zb) lies in it.
  std::pair<std::size_t, std::size_t> candidates(double za, double zb) const {
    const std::size_t hi = std::lower_bound(zmin.begin(), zmin.end(), zb) - zmin.begin();
    const std::size_t lo =
        std::upper_bound(zmax_prefix.begin(), zmax_prefix.begin() + hi, za) - zmax_prefix.begin();
    return {lo, std::max(lo, hi)};
  }
};

// Supports wider than this many cells (radius, at their nearest depth, in cells of their level)
// take the work-group-per-(particle, slice) shader variant (resample_scatter.comp, LARGE).
constexpr double kLargeRadiusCells = 4.0;
// Coarsest level of detail: lattice step 2^kMaxLevel.
constexpr int kMaxLevel = 8;

// Level of detail of a particle: the smallest L with its support radius, in lateral cells at the
// far side of its support (where it spans the fewest cells), at most max_cells · 2^L; 0 when
// max_cells <= 0. Every level-L particle thus spans more than max_cells/2 lattice cells per
// support radius everywhere, which bounds the trilinear interpolation error (tests/gl/lod_test).
int level_of(double z, double h, const PerspectiveGrid& grid, double max_cells) {
  if (!(max_cells > 0.0)) return 0;
  const double far =
      std::max(std::min(z + 2.0 * h, grid.slice_depth(grid.slices() - 1)), grid.z_near());
  const double cells = 2.0 * h / (grid.kappa() * far);
  int level = 0;
  while (level < kMaxLevel && cells > max_cells * double(1 << level)) ++level;
  return level;
}

bool is_large(double z, double h, const PerspectiveGrid& grid, int level) {
  const double nearest = std::max(z - 2.0 * h, grid.z_near());
  return 2.0 * h > kLargeRadiusCells * double(1 << level) * grid.kappa() * nearest;
}

// Whether the slab buffers accumulate the denominator Σ w W: normalising, or the coverage.
bool with_denominator(const Frame& frame) {
  const RenderSettings& s = frame.settings;
  return (s.field.normalize || s.coverage) && !frame.particles.w.empty();
}

// Particles of slices [k_lo, k_hi] in classes c = 2·level + large (is_large). A level-L class also
// takes the particles meeting the lattice's extra layer, up to slice k_hi + 2^L.
std::vector<SlabParticles> prepare_particles(const Frame& frame, const PerspectiveGrid& grid,
                                             int k_lo, int k_hi) {
  const ViewParticles& p = frame.particles;
  const bool denominator = with_denominator(frame);
  const double max_cells = frame.settings.resample_max_radius_cells;
  const std::size_t n = p.size();
  std::vector<double> h(n);
  std::vector<std::uint8_t> cls(n);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n), [&](const auto& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      h[i] = widened_h(p.h[i], p.z[i], grid.kappa(), frame.settings.min_h_cells);
      const int level = level_of(p.z[i], h[i], grid, max_cells);
      cls[i] = std::uint8_t(2 * level + int(is_large(p.z[i], h[i], grid, level)));
    }
  });
  const int classes = 2 * (kMaxLevel + 1);
  std::vector<double> z_hi(classes);
  for (int c = 0; c < classes; ++c) z_hi[c] = grid.slice_depth(k_hi + (c >= 2 ? 1 << (c / 2) : 0));
  const double z_lo = grid.slice_depth(k_lo);
  std::vector<std::vector<std::pair<double, std::uint32_t>>> order(classes);
  for (std::size_t i = 0; i < n; ++i)
    if (p.z[i] + 2.0 * h[i] > z_lo && p.z[i] - 2.0 * h[i] < z_hi[cls[i]])
      order[cls[i]].emplace_back(p.z[i] - 2.0 * h[i], std::uint32_t(i));
  std::vector<SlabParticles> out(classes);
  for (int c = 0; c < classes; ++c) {
    auto& o = order[c];
    tbb::parallel_sort(o.begin(), o.end());
    SlabParticles& s = out[c];
    const std::size_t m = o.size();
    s.pos_h.resize(4 * m);
    s.weights.resize(2 * m);
    s.zmin.resize(m);
    s.zmax_prefix.resize(m);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, m), [&](const auto& r) {
      for (std::size_t k = r.begin(); k != r.end(); ++k) {
        const std::uint32_t i = o[k].second;
        pack_particle(p, h, i, denominator, k, s.pos_h.data(), s.weights.data());
        s.zmin[k] = o[k].first;
        s.zmax_prefix[k] = p.z[i] + 2.0 * h[i];
      }
    });
    for (std::size_t k = 1; k < m; ++k)
      s.zmax_prefix[k] = std::max(s.zmax_prefix[k], s.zmax_prefix[k - 1]);
  }
  return out;
}

// Vertex lattice of level L over a slab of `held` slices: every 2^L-th column, row and slice,
// vertex-aligned with the grid (lattice vertex 0 = grid vertex 0 / the slab's first slice) and
// one vertex beyond the last grid column/row/slice where 2^L does not divide the span, so it
// covers the slab exactly.
glm::ivec3 lattice_dims(const PerspectiveGrid& grid, int level, int held) {
  const int step = 1 << level;
  auto n = [&](int m) { return (m - 1 + step - 1) / step + 1; };
  return {n(grid.columns()), n(grid.rows()), n(held)};
}

// GPU side of the resampling: slice depths, the particle windows of every class, the num/den
// slab buffers and the coarse level lattices.
class SlabResampler {
 public:
  SlabResampler(RenderContext& rc, const Frame& frame, const PerspectiveGrid& grid,
                const std::vector<SlabParticles>& classes, int max_held)
      : grid_(grid),
        normalize_(frame.settings.field.normalize && !frame.particles.w.empty()),
        denominator_(with_denominator(frame)),
        clip_(frame.particles.clip) {
    // Depths of the grid's slices and, for the coarse lattices' extra layer, 2^kMaxLevel beyond.
    const int depth_count = grid.slices() + (1 << kMaxLevel);
    std::vector<float> depths(2 * std::size_t(depth_count));
    for (int k = 0; k < depth_count; ++k) {
      const double z = grid.slice_depth(k);
      depths[2 * k] = float(z);
      depths[2 * k + 1] = k + 1 < grid.slices() ? float(grid.slice_depth(k + 1) - z) : 0.0f;
    }
    depths_ = make_buffer(depths.size() * sizeof(float), &rc.tally(), depths.data());
    slice_floats_ = std::size_t(grid.columns()) * grid.rows();
    const std::size_t bytes = slice_floats_ * max_held * sizeof(float);
    num_ = make_buffer(bytes, &rc.tally());
    den_ = make_buffer(denominator_ ? bytes : 4, &rc.tally());
    const std::string defines =
        "#define KERNEL_TYPE " + std::to_string(int(frame.settings.kernel)) +
        "\n#define DENOMINATOR " + std::to_string(int(denominator_)) + "\n#define ATOMIC_FLOAT " +
        std::to_string(int(rc.atomic_float())) + "\n";
    for (std::size_t c = 0; c < classes.size(); ++c) {
      const SlabParticles& sp = classes[c];
      if (sp.size() == 0) continue;
      Class k;
      k.particles = &sp;
      k.large = c % 2 == 1;
      k.level = int(c / 2);
      k.window = std::make_unique<ParticleWindow>(
          std::vector<HostArray>{{0, 4, sp.pos_h.data()}, {1, 2, sp.weights.data()}}, sp.size(),
          &rc.tally(), k.large ? 65535 : ParticleWindow::kMaxCapacity);
      k.program =
          &rc.programs().get({"resample_scatter.comp"},
                             defines + "#define LARGE " + std::to_string(int(k.large)) + "\n");
      levels_ = std::max(levels_, k.level);
      classes_.push_back(std::move(k));
    }
    for (int level = 1; level <= levels_; ++level) {
      const glm::ivec3 d = lattice_dims(grid, level, max_held);
      const std::size_t lb = std::size_t(d.x) * d.y * d.z * sizeof(float);
      lod_num_.push_back(make_buffer(lb, &rc.tally()));
      lod_den_.push_back(make_buffer(denominator_ ? lb : 4, &rc.tally()));
    }
    if (levels_ > 0)
      upsample_ = &rc.programs().get(
          {"lod_upsample.comp"}, "#define DENOMINATOR " + std::to_string(int(denominator_)) + "\n");
  }

  bool normalize() const { return normalize_; }
  bool denominator() const { return denominator_; }
  int levels() const { return levels_; }
  GLuint num() const { return num_.id(); }
  GLuint den() const { return den_.id(); }
  double upload_seconds() const {
    double s = 0;
    for (const Class& c : classes_) s += c.window->upload_seconds();
    return s;
  }

  // Zeroes num/den and resamples held slices [k0, k0 + held), the coarse levels included (then
  // interpolated into num/den); returns the candidate count.
  std::uint64_t resample(int k0, int held) {
    clear(num_.id(), den_.id(), slice_floats_ * held);
    std::vector<glm::ivec3> dims(levels_ + 1);
    for (int level = 0; level <= levels_; ++level) {
      dims[level] = lattice_dims(grid_, level, held);
      if (level > 0)
        clear(lod_num_[level - 1].id(), lod_den_[level - 1].id(),
              std::size_t(dims[level].x) * dims[level].y * dims[level].z);
    }
    glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
    std::uint64_t candidates = 0;
    int used = 0;  // coarsest level that received particles in this slab
    for (Class& c : classes_) {
      const glm::ivec3 d = dims[c.level];
      const int step = 1 << c.level;
      const auto [lo, hi] =
          c.particles->candidates(grid_.slice_depth(k0), grid_.slice_depth(k0 + (d.z - 1) * step));
      if (lo == hi) continue;
      candidates += hi - lo;
      used = std::max(used, c.level);
      c.program->use();
      bind_grid_uniforms(*c.program);
      glUniform1i(c.program->uniform("u_k0"), k0);
      glUniform1i(c.program->uniform("u_step"), step);
      glUniform1i(c.program->uniform("u_step_z"), step);
      glUniform2i(c.program->uniform("u_dims"), d.x, d.y);
      glUniform1i(c.program->uniform("u_base"), 0);
      glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 2,
                       c.level ? lod_num_[c.level - 1].id() : num_.id());
      glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 3,
                       c.level ? lod_den_[c.level - 1].id() : den_.id());
      for (std::size_t a = lo; a < hi; a += c.window->capacity()) {
        const std::size_t b = std::min(hi, a + c.window->capacity());
        const std::size_t offset = c.window->bind(a, b);
        glUniform1i(c.program->uniform("u_first"), GLint(offset));
        glUniform1i(c.program->uniform("u_count"), GLint(b - a));
        const GLuint groups = c.large ? GLuint(b - a) : GLuint((b - a + 63) / 64);
        glDispatchCompute(groups, GLuint(d.z), 1);
      }
    }
    glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
    // Coarsest used level down to the slab: level L's interpolant is added into level L − 1.
    for (int level = used; level >= 1; --level) {
      upsample_->use();
      const glm::ivec3 t = dims[level - 1], s = dims[level];
      glUniform3i(upsample_->uniform("u_target"), t.x, t.y, t.z);
      glUniform3i(upsample_->uniform("u_source"), s.x, s.y, s.z);
      glUniform1i(upsample_->uniform("u_target_base"), 0);
      glUniform1i(upsample_->uniform("u_source_base"), 0);
      glUniform1i(upsample_->uniform("u_depth_shift"), 1);
      glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 2,
                       level > 1 ? lod_num_[level - 2].id() : num_.id());
      glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 3,
                       level > 1 ? lod_den_[level - 2].id() : den_.id());
      glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 7, lod_num_[level - 1].id());
      glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 8, lod_den_[level - 1].id());
      glDispatchCompute(GLuint((t.x + 7) / 8), GLuint((t.y + 7) / 8), GLuint(t.z));
      glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
    }
    return candidates;
  }

  void bind_grid_uniforms(const Program& prog) const {
    set_grid_uniforms(prog, grid_, clip_);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 4, depths_.id());
  }

 private:
  struct Class {
    const SlabParticles* particles = nullptr;
    std::unique_ptr<ParticleWindow> window;
    const Program* program = nullptr;
    bool large = false;
    int level = 0;  // lattice step 2^level
  };

  void clear(GLuint num, GLuint den, std::size_t floats) const {
    const GLsizeiptr bytes = GLsizeiptr(floats * sizeof(float));
    glClearNamedBufferSubData(num, GL_R32F, 0, bytes, GL_RED, GL_FLOAT, nullptr);
    if (denominator_) glClearNamedBufferSubData(den, GL_R32F, 0, bytes, GL_RED, GL_FLOAT, nullptr);
  }

  const PerspectiveGrid& grid_;
  bool normalize_, denominator_;
  ClipBox clip_;
  std::vector<Class> classes_;
  int levels_ = 0;  // coarsest level with particles
  Buffer depths_, num_, den_;
  std::vector<Buffer> lod_num_, lod_den_;  // level L at [L − 1]
  const Program* upsample_ = nullptr;
  std::size_t slice_floats_ = 0;
};

// Slices per slab such that num/den ([held][rows][columns] floats) fit one SSBO block.
int slab_slices_for(const RenderContext& rc, const PerspectiveGrid& grid, int wanted, int halo) {
  const std::size_t per_slice = std::size_t(grid.columns()) * grid.rows() * sizeof(float);
  const std::size_t fit = std::size_t(std::max(rc.max_ssbo_block(), 0)) / per_slice;
  const int s =
      int(std::min<std::size_t>(std::max(wanted, 1), fit > std::size_t(halo) ? fit - halo : 0));
  if (s < 1) throw std::runtime_error("GL renderer: one grid slice exceeds the SSBO block size");
  return s;
}

}  // namespace

GridSamples resample_slices(RenderContext& rc, const Frame& frame, const PerspectiveGrid& grid,
                            int k0, int k1) {
  if (!(0 <= k0 && k0 < k1 && k1 <= grid.slices()))
    throw std::invalid_argument("resample_slices: need 0 <= k0 < k1 <= slices");
  GridSamples out;
  out.k0 = k0, out.k1 = k1, out.columns = grid.columns(), out.rows = grid.rows();
  const std::size_t per_slice = std::size_t(grid.columns()) * grid.rows();
  out.numerator.assign(per_slice * (k1 - k0), 0.0);
  const bool normalize = frame.settings.field.normalize && !frame.particles.w.empty();
  if (normalize) out.denominator.assign(out.numerator.size(), 0.0);
  const std::vector<SlabParticles> classes = prepare_particles(frame, grid, k0, k1 - 1);
  const int step = slab_slices_for(rc, grid, k1 - k0, 0);
  SlabResampler resampler(rc, frame, grid, classes, step);
  std::vector<float> buf(per_slice * step);
  for (int k = k0; k < k1; k += step) {
    const int held = std::min(step, k1 - k);
    resampler.resample(k, held);
    const std::size_t n = per_slice * held, at = per_slice * (k - k0);
    glGetNamedBufferSubData(resampler.num(), 0, GLsizeiptr(n * sizeof(float)), buf.data());
    std::copy(buf.begin(), buf.begin() + n, out.numerator.begin() + at);
    if (normalize) {
      glGetNamedBufferSubData(resampler.den(), 0, GLsizeiptr(n * sizeof(float)), buf.data());
      std::copy(buf.begin(), buf.begin() + n, out.denominator.begin() + at);
    }
  }
  rc.egl().check("resample_slices");
  return out;
}

Image render_slabs(RenderContext& rc, const Frame& frame, RenderStats& stats) {
  const Camera& cam = frame.view.camera();
  Image image(cam.width, cam.height, 4);
  if (frame.depth.empty || frame.particles.size() == 0) return image;
  const RenderSettings s = resolve_settings(frame.settings, frame.particles, frame.depth);
  const Frame resolved{frame.view, frame.particles, frame.depth, s, frame.world};
  const RenderMode mode = s.mode;
  const bool gradients = mode == RenderMode::Iso || mode == RenderMode::Mixed;
  const PerspectiveGrid grid(frame.view, frame.depth.z_near, frame.depth.z_far, 0, 0,
                             frame.depth.z_uniform);
  stats.grid_columns = grid.columns();
  stats.grid_rows = grid.rows();
  stats.grid_slices = grid.slices();
  const int halo = gradients ? 1 : 0;
  const int S = slab_slices_for(rc, grid, s.slab_slices, halo);
  const int slabs = grid.slab_count(S);
  stats.slabs_total = slabs;
  stats.extra["slab_slices"] = S;

  auto t0 = Clock::now();
  const std::vector<SlabParticles> classes =
      prepare_particles(resolved, grid, 0, grid.slices() - 1);
  stats.stage_seconds["sort"] = seconds_since(t0);
  std::size_t large = 0;
  nlohmann::json per_level = nlohmann::json::array();
  for (std::size_t c = 0; c < classes.size(); c += 2) {
    large += classes[c + 1].size();
    per_level.push_back(classes[c].size() + classes[c + 1].size());
  }
  stats.extra["large_particles"] = large;
  stats.extra["lod_particles"] = per_level;  // particles prepared per level of detail

  t0 = Clock::now();
  SlabResampler resampler(rc, resolved, grid, classes, S + halo);
  const bool coverage = s.coverage && resampler.denominator();
  const std::size_t rays = std::size_t(grid.columns()) * grid.rows();
  Buffer ray_state = make_buffer(rays * 16, &rc.tally());
  Buffer ray_last = make_buffer(rays * 16, &rc.tally());
  Buffer ray_coverage = make_buffer(coverage ? rays * 4 : 4, &rc.tally());
  const float init_state[4] = {0.0f, 0.0f, 0.0f, 0.0f}, zero4[4] = {0, 0, 0, 0};
  glClearNamedBufferData(ray_state.id(), GL_RGBA32F, GL_RGBA, GL_FLOAT, init_state);
  glClearNamedBufferData(ray_last.id(), GL_RGBA32F, GL_RGBA, GL_FLOAT, zero4);
  glClearNamedBufferData(ray_coverage.id(), GL_R32F, GL_RED, GL_FLOAT, zero4);
  Buffer counter = make_buffer(4, &rc.tally());
  const std::vector<float> baked = TransferFunction::from_spec(s.tf).bake();
  Texture tf = make_texture_1d(GL_RGBA32F, TransferFunction::kBakedSize, GL_RGBA, baked.data(),
                               &rc.tally(), 16);
  const int mode_id = mode == RenderMode::Dvr ? 1 : mode == RenderMode::Iso ? 2 : 3;
  const Program& cast = rc.programs().get(
      {"raymarch_slab.comp"}, "#define MODE " + std::to_string(mode_id) + "\n#define NORMALIZE " +
                                  std::to_string(int(resampler.normalize())) +
                                  "\n#define COVERAGE " + std::to_string(int(coverage)) + "\n");
  std::vector<float> iso(s.iso_values.begin(), s.iso_values.end());
  if (iso.size() > 8) throw std::invalid_argument("GL renderer: at most 8 iso values");
  glFinish();
  double setup = seconds_since(t0), resample_s = 0.0, raycast_s = 0.0;

  for (int slab = 0; slab < slabs; ++slab) {
    const int k0 = slab * S, k1 = std::min(k0 + S, grid.slices());
    const int held = std::min(k1 + halo, grid.slices()) - k0;
    t0 = Clock::now();
    stats.particles_resampled += resampler.resample(k0, held);
    glFinish();
    resample_s += seconds_since(t0);

    t0 = Clock::now();
    cast.use();
    resampler.bind_grid_uniforms(cast);
    set_tf_uniforms(cast, s);
    glBindTextureUnit(0, tf.id());
    glUniform1i(cast.uniform("u_k0"), k0);
    glUniform1i(cast.uniform("u_k1"), k1);
    set_march_uniforms(cast, grid, s, iso);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 2, resampler.num());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 3, resampler.den());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 5, ray_state.id());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 6, ray_last.id());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 7, ray_coverage.id());
    const GLuint zero = 0;
    glClearNamedBufferData(counter.id(), GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT, &zero);
    glBindBufferBase(GL_ATOMIC_COUNTER_BUFFER, 0, counter.id());
    glDispatchCompute(GLuint((grid.columns() + 7) / 8), GLuint((grid.rows() + 7) / 8), 1);
    glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT | GL_ATOMIC_COUNTER_BARRIER_BIT |
                    GL_BUFFER_UPDATE_BARRIER_BIT);
    GLuint active = 0;
    glGetNamedBufferSubData(counter.id(), 0, 4, &active);
    raycast_s += seconds_since(t0);
    ++stats.slabs_processed;
    if (active == 0) {
      stats.slabs_skipped = slabs - slab - 1;
      break;
    }
  }
  rc.egl().check("slab rendering");

  t0 = Clock::now();
  read_ray_image(ray_state, image);
  stats.stage_seconds["readback"] = seconds_since(t0);
  stats.stage_seconds["upload"] = resampler.upload_seconds();
  stats.stage_seconds["setup"] = setup;
  stats.stage_seconds["resample"] = resample_s - resampler.upload_seconds();
  stats.stage_seconds["raycast"] = raycast_s;
  return image;
}

}  // namespace sphstream::runtime::gl
