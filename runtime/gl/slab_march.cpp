// The slab loop's resampler and ray caster (slab_march.h).
#include "runtime/gl/slab_march.h"

#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "runtime/core/stage_timer.h"
#include "runtime/core/transfer_function.h"
#include "runtime/gl/volume_uniforms.h"

namespace sphstream::runtime::gl {

namespace {

// Vertex lattice of level L over a slab of `held` slices: every 2^L-th column, row and slice,
// vertex-aligned with the grid (lattice vertex 0 = grid vertex 0 / the slab's first slice) and
// one vertex beyond the last grid column/row/slice where 2^L does not divide the span, so it
// covers the slab exactly.
glm::ivec3 lattice_dims(const PerspectiveGrid& grid, int level, int held) {
  const int step = 1 << level;
  auto n = [&](int m) { return (m - 1 + step - 1) / step + 1; };
  return {n(grid.columns()), n(grid.rows()), n(held)};
}

}  // namespace

int slab_level_of(double z, double h, const PerspectiveGrid& grid, double max_cells) {
  if (!(max_cells > 0.0)) return 0;
  const double far =
      std::max(std::min(z + 2.0 * h, grid.slice_depth(grid.slices() - 1)), grid.z_near());
  const double cells = 2.0 * h / (grid.kappa() * far);
  int level = 0;
  while (level < kMaxSlabLevel && cells > max_cells * double(1 << level)) ++level;
  return level;
}

bool is_large_support(double z, double h, const PerspectiveGrid& grid, int level) {
  const double nearest = std::max(z - 2.0 * h, grid.z_near());
  return 2.0 * h > kSlabLargeRadiusCells * double(1 << level) * grid.kappa() * nearest;
}

std::vector<float> slice_depth_table(const PerspectiveGrid& grid) {
  const int depth_count = grid.slices() + (1 << kMaxSlabLevel);
  std::vector<float> depths(2 * std::size_t(depth_count));
  for (int k = 0; k < depth_count; ++k) {
    const double z = grid.slice_depth(k);
    depths[2 * k] = float(z);
    depths[2 * k + 1] = k + 1 < grid.slices() ? float(grid.slice_depth(k + 1) - z) : 0.0f;
  }
  return depths;
}

SlabResampler::SlabResampler(RenderContext& rc, const RenderSettings& s, bool weights,
                             const ClipBox& clip, const PerspectiveGrid& grid,
                             std::vector<SlabClass*> classes, int max_held)
    : grid_(grid),
      normalize_(s.field.normalize && weights),
      denominator_((s.field.normalize || s.coverage) && weights),
      clip_(clip) {
  const std::vector<float> depths = slice_depth_table(grid);
  depths_ = make_buffer(depths.size() * sizeof(float), &rc.tally(), depths.data());
  slice_floats_ = std::size_t(grid.columns()) * grid.rows();
  const std::size_t bytes = slice_floats_ * max_held * sizeof(float);
  num_ = make_buffer(bytes, &rc.tally());
  den_ = make_buffer(denominator_ ? bytes : 4, &rc.tally());
  const std::string defines = "#define KERNEL_TYPE " + std::to_string(int(s.kernel)) +
                              "\n#define DENOMINATOR " + std::to_string(int(denominator_)) +
                              "\n#define ATOMIC_FLOAT " + std::to_string(int(rc.atomic_float())) +
                              "\n";
  for (SlabClass* c : classes) {
    if (c->size() == 0) continue;
    const Program* program =
        &rc.programs().get({"resample_scatter.comp"},
                           defines + "#define LARGE " + std::to_string(int(c->large())) + "\n");
    levels_ = std::max(levels_, c->level());
    classes_.push_back({c, program});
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

SlabResampler::~SlabResampler() = default;

std::uint64_t SlabResampler::uploaded_bytes() const {
  std::uint64_t n = 0;
  for (const Class& c : classes_) n += c.particles->uploaded_particles();
  return 24 * n;
}

double SlabResampler::upload_seconds() const {
  double s = 0;
  for (const Class& c : classes_) s += c.particles->upload_seconds();
  return s;
}

std::uint64_t SlabResampler::resample(int k0, int held) {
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
    const glm::ivec3 d = dims[c.particles->level()];
    const int step = 1 << c.particles->level();
    const auto [lo, hi] = c.particles->candidates(k0, k0 + (d.z - 1) * step);
    if (lo == hi) continue;
    candidates += hi - lo;
    used = std::max(used, c.particles->level());
    c.program->use();
    bind_grid_uniforms(*c.program);
    glUniform1i(c.program->uniform("u_k0"), k0);
    glUniform1i(c.program->uniform("u_step"), step);
    glUniform1i(c.program->uniform("u_step_z"), step);
    glUniform2i(c.program->uniform("u_dims"), d.x, d.y);
    glUniform1i(c.program->uniform("u_base"), 0);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 2,
                     c.particles->level() ? lod_num_[c.particles->level() - 1].id() : num_.id());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 3,
                     c.particles->level() ? lod_den_[c.particles->level() - 1].id() : den_.id());
    for (std::size_t a = lo; a < hi; a += c.particles->capacity()) {
      const std::size_t b = std::min(hi, a + c.particles->capacity());
      const std::size_t offset = c.particles->bind(a, b);
      glUniform1i(c.program->uniform("u_first"), GLint(offset));
      glUniform1i(c.program->uniform("u_count"), GLint(b - a));
      const GLuint groups = c.particles->large() ? GLuint(b - a) : GLuint((b - a + 63) / 64);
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
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 2, level > 1 ? lod_num_[level - 2].id() : num_.id());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 3, level > 1 ? lod_den_[level - 2].id() : den_.id());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 7, lod_num_[level - 1].id());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 8, lod_den_[level - 1].id());
    glDispatchCompute(GLuint((t.x + 7) / 8), GLuint((t.y + 7) / 8), GLuint(t.z));
    glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
  }
  return candidates;
}

void SlabResampler::bind_grid_uniforms(const Program& prog) const {
  set_grid_uniforms(prog, grid_, clip_);
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 4, depths_.id());
}

void SlabResampler::clear(GLuint num, GLuint den, std::size_t floats) const {
  const GLsizeiptr bytes = GLsizeiptr(floats * sizeof(float));
  glClearNamedBufferSubData(num, GL_R32F, 0, bytes, GL_RED, GL_FLOAT, nullptr);
  if (denominator_) glClearNamedBufferSubData(den, GL_R32F, 0, bytes, GL_RED, GL_FLOAT, nullptr);
}

SlabCaster::SlabCaster(RenderContext& rc, const RenderSettings& s, const PerspectiveGrid& grid,
                       bool normalize, bool coverage)
    : grid_(grid), s_(s), iso_(s.iso_values.begin(), s.iso_values.end()) {
  if (iso_.size() > 8) throw std::invalid_argument("GL renderer: at most 8 iso values");
  const std::size_t rays = std::size_t(grid.columns()) * grid.rows();
  ray_state_ = make_buffer(rays * 16, &rc.tally());
  ray_last_ = make_buffer(rays * 16, &rc.tally());
  ray_coverage_ = make_buffer(coverage ? rays * 4 : 4, &rc.tally());
  const float zero4[4] = {0.0f, 0.0f, 0.0f, 0.0f};
  glClearNamedBufferData(ray_state_.id(), GL_RGBA32F, GL_RGBA, GL_FLOAT, zero4);
  glClearNamedBufferData(ray_last_.id(), GL_RGBA32F, GL_RGBA, GL_FLOAT, zero4);
  glClearNamedBufferData(ray_coverage_.id(), GL_R32F, GL_RED, GL_FLOAT, zero4);
  counter_ = make_buffer(4, &rc.tally());
  const std::vector<float> baked = TransferFunction::from_spec(s.tf).bake();
  tf_ = make_texture_1d(GL_RGBA32F, TransferFunction::kBakedSize, GL_RGBA, baked.data(),
                        &rc.tally(), 16);
  const int mode_id = s.mode == RenderMode::Dvr ? 1 : s.mode == RenderMode::Iso ? 2 : 3;
  program_ = &rc.programs().get({"raymarch_slab.comp"},
                                "#define MODE " + std::to_string(mode_id) + "\n#define NORMALIZE " +
                                    std::to_string(int(normalize)) + "\n#define COVERAGE " +
                                    std::to_string(int(coverage)) + "\n");
}

GLuint SlabCaster::cast(const SlabResampler& resampler, int k0, int k1) {
  const Program& cast = *program_;
  cast.use();
  resampler.bind_grid_uniforms(cast);
  set_tf_uniforms(cast, s_);
  glBindTextureUnit(0, tf_.id());
  glUniform1i(cast.uniform("u_k0"), k0);
  glUniform1i(cast.uniform("u_k1"), k1);
  set_march_uniforms(cast, grid_, s_, iso_);
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 2, resampler.num());
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 3, resampler.den());
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 5, ray_state_.id());
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 6, ray_last_.id());
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 7, ray_coverage_.id());
  const GLuint zero = 0;
  glClearNamedBufferData(counter_.id(), GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT, &zero);
  glBindBufferBase(GL_ATOMIC_COUNTER_BUFFER, 0, counter_.id());
  glDispatchCompute(GLuint((grid_.columns() + 7) / 8), GLuint((grid_.rows() + 7) / 8), 1);
  glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT | GL_ATOMIC_COUNTER_BARRIER_BIT |
                  GL_BUFFER_UPDATE_BARRIER_BIT);
  GLuint active = 0;
  glGetNamedBufferSubData(counter_.id(), 0, 4, &active);
  return active;
}

void SlabCaster::read(Image& image) const { read_ray_image(ray_state_, image); }

SlabMarch plan_slabs(const RenderContext& rc, const PerspectiveGrid& grid, const RenderSettings& s,
                     RenderStats& stats) {
  const bool gradients = s.mode == RenderMode::Iso || s.mode == RenderMode::Mixed;
  SlabMarch m{grid, 1, gradients ? 1 : 0};
  m.slab_slices = slab_slices_for(rc, grid, s.slab_slices, m.halo);
  stats.grid_columns = grid.columns();
  stats.grid_rows = grid.rows();
  stats.grid_slices = grid.slices();
  stats.slabs_total = m.slabs();
  stats.extra["slab_slices"] = m.slab_slices;
  return m;
}

bool SlabMarch::march(SlabResampler& resampler, SlabCaster& caster, int slab, RenderStats& stats) {
  const int k0 = slab * slab_slices, k1 = std::min(k0 + slab_slices, grid.slices());
  const int held = std::min(k1 + halo, grid.slices()) - k0;
  auto t0 = Clock::now();
  stats.particles_resampled += resampler.resample(k0, held);
  glFinish();
  resample_seconds += seconds_since(t0);
  t0 = Clock::now();
  const GLuint active = caster.cast(resampler, k0, k1);
  raycast_seconds += seconds_since(t0);
  ++stats.slabs_processed;
  if (active == 0) stats.slabs_skipped = grid.slab_count(slab_slices) - slab - 1;
  return active > 0;
}

int slab_slices_for(const RenderContext& rc, const PerspectiveGrid& grid, int wanted, int halo) {
  const std::size_t per_slice = std::size_t(grid.columns()) * grid.rows() * sizeof(float);
  const std::size_t fit = std::size_t(std::max(rc.max_ssbo_block(), 0)) / per_slice;
  const int s =
      int(std::min<std::size_t>(std::max(wanted, 1), fit > std::size_t(halo) ? fit - halo : 0));
  if (s < 1) throw std::runtime_error("GL renderer: one grid slice exceeds the SSBO block size");
  return s;
}

}  // namespace sphstream::runtime::gl
