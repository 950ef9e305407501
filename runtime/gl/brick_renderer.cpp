// The data-adaptive grid on the GPU (brick_renderer.h).
#include "runtime/gl/brick_renderer.h"

#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "runtime/core/brick_grid.h"
#include "runtime/core/kernel.h"
#include "runtime/core/perspective_grid.h"
#include "runtime/core/stage_timer.h"
#include "runtime/core/transfer_function.h"
#include "runtime/gl/brick_march.h"
#include "runtime/gl/particle_window.h"
#include "runtime/gl/volume_uniforms.h"

namespace sphstream::runtime::gl {
namespace {

constexpr int kLevels = kBrickLevels;

// The particles reaching bricks of one level, in one size class, ordered by their first slab:
// the candidates of slab s are the contiguous range whose slab_lo <= s and running maximum of
// slab_hi >= s. Within a first slab they are ordered by depth, so that the invocations of one
// SIMD batch of resample_scatter.comp (neighbouring particles, one slice) meet that slice
// together: in arbitrary order most lanes of a batch lie too far in front or behind and idle
// through the others' loops.
struct LevelParticles {
  int level = 0;
  bool large = false;
  bool lod = false;  // interpolated: scattered into the level's LOD lattice (brick_grid.h)
  std::vector<float> pos_h, weights;  // view x, y, z, h_eff; q, w
  std::vector<int> slab_lo, slab_hi_prefix;
  std::size_t size() const { return slab_lo.size(); }
  std::pair<std::size_t, std::size_t> candidates(int s) const {
    const std::size_t hi = std::upper_bound(slab_lo.begin(), slab_lo.end(), s) - slab_lo.begin();
    const std::size_t lo =
        std::lower_bound(slab_hi_prefix.begin(), slab_hi_prefix.begin() + hi, s) -
        slab_hi_prefix.begin();
    return {lo, std::max(lo, hi)};
  }
};

std::vector<LevelParticles> level_particles(const Frame& frame, const BrickGrid& bg,
                                            const std::vector<double>& h, bool denominator) {
  const ViewParticles& p = frame.particles;
  const PerspectiveGrid& grid = bg.grid();
  // Class (lod·kLevels + level)·2 + large: exact in the bricks of each level L >= P it reaches,
  // and in the LOD lattice of level P when it also reaches bricks finer than P.
  std::vector<std::vector<std::tuple<int, float, std::uint32_t>>> order(kBrickClasses);
  for (std::size_t n = 0; n < p.size(); ++n) {
    const std::uint32_t mask = bg.level_mask(std::uint32_t(n));
    if (!mask) continue;
    const int P = bg.particle_level(std::uint32_t(n));
    const double nearest = std::max(p.z[n] - kKernelSupport * h[n], grid.z_near());
    auto add = [&](int level, bool lod) {
      const bool large = kKernelSupport * h[n] >
                         kBrickLargeRadiusCells * double(1 << level) * grid.kappa() * nearest;
      order[(int(lod) * kLevels + level) * 2 + large].emplace_back(bg.slab_lo(std::uint32_t(n)),
                                                                   float(p.z[n]), std::uint32_t(n));
    };
    for (int level = P; level < kLevels; ++level)
      if (mask & (1u << level)) add(level, false);
    if (mask & ((1u << P) - 1u)) add(P, true);
  }
  std::vector<LevelParticles> out(kBrickClasses);
  for (int c = 0; c < kBrickClasses; ++c) {
    auto& o = order[c];
    tbb::parallel_sort(o.begin(), o.end());
    LevelParticles& lp = out[c];
    lp.level = (c / 2) % kLevels;
    lp.large = c % 2 == 1;
    lp.lod = c >= 2 * kLevels;
    const std::size_t m = o.size();
    lp.pos_h.resize(4 * m);
    lp.weights.resize(2 * m);
    lp.slab_lo.resize(m);
    lp.slab_hi_prefix.resize(m);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, m), [&](const auto& r) {
      for (std::size_t k = r.begin(); k != r.end(); ++k) {
        const auto [lo, z, i] = o[k];
        pack_particle(p, h, i, denominator, k, lp.pos_h.data(), lp.weights.data());
        lp.slab_lo[k] = lo;
        lp.slab_hi_prefix[k] = bg.slab_hi(i);
      }
    });
    for (std::size_t k = 1; k < m; ++k)
      lp.slab_hi_prefix[k] = std::max(lp.slab_hi_prefix[k], lp.slab_hi_prefix[k - 1]);
  }
  return out;
}

// A class's particles as the host prepared them, uploaded through a window.
class HostBrickClass : public SlabClass {
 public:
  HostBrickClass(RenderContext& rc, const LevelParticles& p)
      : SlabClass(p.level, p.large, p.lod),
        p_(p),
        window_(std::vector<HostArray>{{0, 4, p.pos_h.data()}, {1, 2, p.weights.data()}}, p.size(),
                &rc.tally(), p.large ? 65535 : ParticleWindow::kMaxCapacity) {}
  std::size_t size() const override { return p_.size(); }
  std::pair<std::size_t, std::size_t> candidates(int slab, int) const override {
    return p_.candidates(slab);
  }
  std::size_t capacity() const override { return window_.capacity(); }
  std::size_t bind(std::size_t a, std::size_t b) override { return window_.bind(a, b); }
  double upload_seconds() const override { return window_.upload_seconds(); }
  std::size_t uploaded_particles() const override { return window_.uploaded_particles(); }

 private:
  const LevelParticles& p_;
  ParticleWindow window_;
};

void set_brick_uniforms(const Program& prog, const BrickGrid& bg, const GLint* offsets) {
  glUniform2i(prog.uniform("u_tiles"), bg.tiles_x(), bg.tiles_y());
  glUniform1i(prog.uniform("u_slab_slices"), bg.slab_slices());
  glUniform1iv(prog.uniform("u_lattice_offset"), kLevels, offsets);
  glUniform1i(prog.uniform("u_depth_finer"), bg.depth_finer());
}

// Whether every tile beside tile t (of slab levels lv) is empty or has t's level
// (UNIFORM_NEIGHBOURHOOD in raymarch_bricks.comp).
bool uniform_neighbourhood(const BrickGrid& bg, const std::int8_t* lv, int t) {
  const int tx = t % bg.tiles_x(), ty = t / bg.tiles_x();
  for (int y = std::max(ty - 1, 0); y <= std::min(ty + 1, bg.tiles_y() - 1); ++y)
    for (int x = std::max(tx - 1, 0); x <= std::min(tx + 1, bg.tiles_x() - 1); ++x) {
      const int other = lv[y * bg.tiles_x() + x];
      if (other != BrickGrid::kEmpty && other != lv[t]) return false;
    }
  return true;
}

// Whether every ray of tile t and of the tiles within two of it has terminated (live counts).
bool retired(const BrickGrid& bg, const std::vector<GLint>& live, int t) {
  const int tx = t % bg.tiles_x(), ty = t / bg.tiles_x();
  for (int y = std::max(ty - 2, 0); y <= std::min(ty + 2, bg.tiles_y() - 1); ++y)
    for (int x = std::max(tx - 2, 0); x <= std::min(tx + 2, bg.tiles_x() - 1); ++x)
      if (live[std::size_t(y) * bg.tiles_x() + x] > 0) return false;
  return true;
}

GLuint groups_for(std::size_t invocations) { return GLuint((invocations + 63) / 64); }

}  // namespace

Image render_bricks(RenderContext& rc, const Frame& frame, RenderStats& stats) {
  const Camera& cam = frame.view.camera();
  Image image(cam.width, cam.height, 4);
  if (frame.depth.empty || frame.particles.size() == 0) return image;
  const RenderSettings s = resolve_settings(frame.settings, frame.particles, frame.depth);
  const ViewParticles& p = frame.particles;
  const bool denominator = (s.field.normalize || s.coverage) && !p.w.empty();
  const auto t0 = Clock::now();
  const PerspectiveGrid grid(frame.view, frame.depth.z_near, frame.depth.z_far, 0, 0,
                             frame.depth.z_uniform);
  const std::vector<double> h = widened_smoothing(p, grid.kappa(), s.min_h_cells);
  const BrickGrid bg(grid, p, h, s.slab_slices, brick_grid_options(s));
  const std::vector<LevelParticles> prepared = level_particles(frame, bg, h, denominator);
  stats.stage_seconds["bricks"] = seconds_since(t0);
  describe_brick_grid(bg, stats);
  std::vector<std::unique_ptr<HostBrickClass>> classes;
  std::vector<SlabClass*> pointers;
  for (const LevelParticles& lp : prepared) {
    if (lp.size() == 0) continue;
    classes.push_back(std::make_unique<HostBrickClass>(rc, lp));
    pointers.push_back(classes.back().get());
  }
  return march_bricks(rc, s, bg, pointers, !p.w.empty(), p.clip, cam, stats);
}

Image march_bricks(RenderContext& rc, const RenderSettings& s, const BrickGrid& bg,
                   const std::vector<SlabClass*>& classes, bool weights, const ClipBox& clip,
                   const Camera& cam, RenderStats& stats) {
  Image image(cam.width, cam.height, 4);
  const PerspectiveGrid& grid = bg.grid();
  const bool normalize = s.field.normalize && weights;
  const bool denominator = (s.field.normalize || s.coverage) && weights;
  const bool coverage = s.coverage && denominator;
  stats.grid_columns = grid.columns();
  stats.grid_rows = grid.rows();
  stats.grid_slices = grid.slices();
  stats.slabs_total = bg.slabs();

  auto t0 = Clock::now();
  // Lattices only for the levels some brick of the frame has (level 0 alone is the size of a
  // full-grid slab).
  const std::vector<std::uint64_t> per_level = bg.bricks_per_level();
  GLint offsets[kLevels];
  std::size_t total = 0;
  for (int level = 0; level < kLevels; ++level) {
    const glm::ivec3 d = bg.slab_lattice_dims(level);
    offsets[level] = GLint(total);
    if (per_level[level] > 0) total += std::size_t(d.x) * d.y * d.z;
  }
  if (total * sizeof(float) > std::size_t(std::max(rc.max_ssbo_block(), 0)))
    throw std::runtime_error(
        "GL renderer: the adaptive grid's slab exceeds the SSBO block size (lower "
        "--slab or use --grid full)");
  // LOD lattices (levels 1 … 4) for the interpolated particles, laid out as the brick lattices.
  bool lod_level[kLevels] = {};
  for (const SlabClass* c : classes)
    if (c->lod() && c->size() > 0) lod_level[c->level()] = true;
  int lod_top = 0;  // coarsest LOD level
  for (int level = 1; level < kLevels; ++level)
    if (lod_level[level]) lod_top = level;
  GLint lod_offsets[kLevels] = {};
  std::size_t lod_total = 0;
  for (int level = 1; level <= lod_top; ++level) {
    const glm::ivec3 d = bg.lod_lattice_dims(level);
    lod_offsets[level] = GLint(lod_total);
    lod_total += std::size_t(d.x) * d.y * d.z;
  }
  if (lod_total * sizeof(float) > std::size_t(std::max(rc.max_ssbo_block(), 0)))
    throw std::runtime_error("GL renderer: the adaptive grid's LOD lattices exceed the SSBO block");
  // The lattices, faces and ray states are kept in the context from frame to frame; every frame
  // clears what it reads before writing it.
  const Buffer& lod_num = rc.scratch("bricks.lod_num", lod_total * sizeof(float));
  const Buffer& lod_den = rc.scratch("bricks.lod_den", denominator ? lod_total * sizeof(float) : 4);
  const Buffer& num = rc.scratch("bricks.num", total * sizeof(float));
  const Buffer& den = rc.scratch("bricks.den", denominator ? total * sizeof(float) : 4);
  const std::size_t face_floats = std::size_t(bg.padded_columns()) * bg.padded_rows();
  const Buffer* face_num[2] = {&rc.scratch("bricks.face_num0", face_floats * 4),
                               &rc.scratch("bricks.face_num1", face_floats * 4)};
  const Buffer* face_den[2] = {&rc.scratch("bricks.face_den0", face_floats * 4),
                               &rc.scratch("bricks.face_den1", face_floats * 4)};
  Buffer levels = make_buffer(std::size_t(bg.tile_count()) * sizeof(GLint), &rc.tally());
  const int depth_count = bg.slabs() * bg.slab_slices() + 2;
  std::vector<float> depths(2 * std::size_t(depth_count));
  for (int k = 0; k < depth_count; ++k) {
    const double z = grid.slice_depth(k);
    depths[2 * k] = float(z);
    depths[2 * k + 1] = float(grid.slice_depth(k + 1) - z);
  }
  Buffer depth_buf = make_buffer(depths.size() * sizeof(float), &rc.tally(), depths.data());
  const std::size_t rays = std::size_t(grid.columns()) * grid.rows();
  const Buffer& ray_state = rc.scratch("bricks.ray_state", rays * 16);
  const float init_state[4] = {0.0f, 0.0f, 0.0f, 0.0f};
  glClearNamedBufferData(ray_state.id(), GL_RGBA32F, GL_RGBA, GL_FLOAT, init_state);
  // Live rays per tile (tile_live in raymarch_bricks.comp): a tile leaves the ray casting once
  // all its rays have terminated. The list of the tiles one slab marches.
  std::vector<GLint> live(std::size_t(bg.tile_count()));
  for (int t = 0; t < bg.tile_count(); ++t) {
    const int tx = t % bg.tiles_x(), ty = t / bg.tiles_x();
    live[t] = std::min(BrickGrid::kTile, grid.columns() - BrickGrid::kTile * tx) *
              std::min(BrickGrid::kTile, grid.rows() - BrickGrid::kTile * ty);
  }
  Buffer tile_live = make_buffer(live.size() * sizeof(GLint), &rc.tally(), live.data());
  Buffer tile_list = make_buffer(live.size() * sizeof(GLint), &rc.tally());
  std::vector<GLint> marched, uniform_tiles;
  marched.reserve(live.size());
  uniform_tiles.reserve(live.size());
  std::vector<std::int8_t> effective(live.size());  // the slab's levels, retired tiles empty
  std::uint64_t bricks_retired = 0;
  const std::vector<float> baked = TransferFunction::from_spec(s.tf).bake();
  Texture tf = make_texture_1d(GL_RGBA32F, TransferFunction::kBakedSize, GL_RGBA, baked.data(),
                               &rc.tally(), 16);

  auto define = [](const char* name, int v) {
    return std::string("#define ") + name + " " + std::to_string(v) + "\n";
  };
  const std::string norm = define("NORMALIZE", normalize) + define("DENOMINATOR", denominator) +
                           define("COVERAGE", coverage);
  const std::string scatter_defines = define("KERNEL_TYPE", int(s.kernel)) +
                                      define("DENOMINATOR", denominator) +
                                      define("ATOMIC_FLOAT", rc.atomic_float());
  struct Scatter {
    SlabClass* particles;
    const Program* program;
  };
  std::vector<Scatter> scatters;
  for (SlabClass* c : classes) {
    if (c->size() == 0) continue;
    scatters.push_back(
        {c,
         &rc.programs().get({"resample_scatter.comp"},
                            scatter_defines + define("LARGE", c->large()) +
                                (c->lod() ? std::string() : std::string("#define CULL_LEVEL\n")))});
  }
  const Program& upsample =
      rc.programs().get({"lod_upsample.comp"}, define("DENOMINATOR", denominator));
  // Adds the interpolant of LOD level `from` to level from − 1 of (tnum, tden) at target_base:
  // the LOD lattice of that level, or the brick lattice (finer in depth) when into_bricks.
  auto upsample_level = [&](int from, GLuint tnum, GLuint tden, GLint target_base,
                            bool into_bricks) {
    const glm::ivec3 src = bg.lod_lattice_dims(from);
    const glm::ivec3 t =
        into_bricks ? bg.slab_lattice_dims(from - 1) : bg.lod_lattice_dims(from - 1);
    upsample.use();
    glUniform3i(upsample.uniform("u_target"), t.x, t.y, t.z);
    glUniform3i(upsample.uniform("u_source"), src.x, src.y, src.z);
    glUniform1i(upsample.uniform("u_target_base"), target_base);
    glUniform1i(upsample.uniform("u_source_base"), lod_offsets[from]);
    glUniform1i(upsample.uniform("u_depth_shift"),
                from - (into_bricks ? bg.depth_level(from - 1) : from - 1));
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 2, tnum);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 3, tden);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 7, lod_num.id());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 8, lod_den.id());
    glDispatchCompute(GLuint((t.x + 7) / 8), GLuint((t.y + 7) / 8), GLuint(t.z));
    glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
  };
  const Program* stitch[3];
  for (int pass = 0; pass < 3; ++pass)
    stitch[pass] = &rc.programs().get({"stitch_bricks.comp"},
                                      norm + "#define PASS " + std::to_string(pass + 1) + "\n");
  const RenderMode mode = s.mode;
  const int mode_id = mode == RenderMode::Dvr ? 1 : mode == RenderMode::Iso ? 2 : 3;
  // [0]: tiles with a brick of another level beside them; [1]: the rest (UNIFORM_NEIGHBOURHOOD).
  const Program* cast[2];
  for (int uniform = 0; uniform < 2; ++uniform)
    cast[uniform] = &rc.programs().get(
        {"raymarch_bricks.comp"},
        norm + define("MODE", mode_id) + define("UNIFORM_NEIGHBOURHOOD", mode_id != 1 && uniform));
  std::vector<float> iso(s.iso_values.begin(), s.iso_values.end());
  if (iso.size() > 8) throw std::invalid_argument("GL renderer: at most 8 iso values");
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 2, num.id());
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 3, den.id());
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 4, depth_buf.id());
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 9, levels.id());
  glFinish();
  double setup = seconds_since(t0), resample_s = 0.0, stitch_s = 0.0, raycast_s = 0.0;
  std::uint64_t candidates = 0, samples_bound = 0, tiles_marched = 0, tiles_mixed = 0;

  for (int slab = 0; slab < bg.slabs(); ++slab) {
    // Retired tiles: every ray within two tiles has terminated. Their bricks are left out from
    // here on as if empty (neither resampled, stitched nor marched), which changes no live ray:
    // live rays read their own and the adjacent tiles' lattices only (normals), those tiles
    // share no vertex with a retired one, and a brick's values come from particles, from its
    // faces' coarser neighbours and from the brick in front, never from further away.
    std::copy(bg.slab_levels(slab), bg.slab_levels(slab) + bg.tile_count(), effective.begin());
    for (int t = 0; t < bg.tile_count(); ++t)
      if (effective[t] != BrickGrid::kEmpty && retired(bg, live, t)) {
        effective[t] = BrickGrid::kEmpty;
        ++bricks_retired;
      }
    const std::int8_t* lv = effective.data();
    bool present[kLevels] = {};
    for (int t = 0; t < bg.tile_count(); ++t)
      if (lv[t] != BrickGrid::kEmpty) present[lv[t]] = true;
    const int k0 = slab * bg.slab_slices();
    if (std::none_of(present, present + kLevels, [](bool b) { return b; })) {
      // Every brick empty: nothing to resample or march; the next slab's near face is 0.
      glClearNamedBufferData(face_num[slab % 2]->id(), GL_R32F, GL_RED, GL_FLOAT, nullptr);
      glClearNamedBufferData(face_den[slab % 2]->id(), GL_R32F, GL_RED, GL_FLOAT, nullptr);
      ++stats.slabs_skipped;
      continue;
    }
    t0 = Clock::now();
    std::vector<GLint> lv32(lv, lv + bg.tile_count());
    glNamedBufferSubData(levels.id(), 0, GLsizeiptr(lv32.size() * sizeof(GLint)), lv32.data());
    for (int level = 0; level < kLevels; ++level) {
      if (!present[level]) continue;
      const glm::ivec3 d = bg.slab_lattice_dims(level);
      const GLintptr at = GLintptr(offsets[level]) * 4;
      const GLsizeiptr bytes = GLsizeiptr(d.x) * d.y * d.z * 4;
      glClearNamedBufferSubData(num.id(), GL_R32F, at, bytes, GL_RED, GL_FLOAT, nullptr);
      if (denominator)
        glClearNamedBufferSubData(den.id(), GL_R32F, at, bytes, GL_RED, GL_FLOAT, nullptr);
    }
    if (lod_top > 0) {
      glClearNamedBufferData(lod_num.id(), GL_R32F, GL_RED, GL_FLOAT, nullptr);
      if (denominator) glClearNamedBufferData(lod_den.id(), GL_R32F, GL_RED, GL_FLOAT, nullptr);
    }
    glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
    for (Scatter& sc : scatters) {
      const int level = sc.particles->level();
      if (!sc.particles->lod() && !present[level]) continue;
      const auto [lo, hi] = sc.particles->candidates(slab, slab);
      if (lo == hi) continue;
      candidates += hi - lo;
      const bool lod = sc.particles->lod();
      const glm::ivec3 d = lod ? bg.lod_lattice_dims(level) : bg.slab_lattice_dims(level);
      const Program& prog = *sc.program;
      prog.use();
      set_grid_uniforms(prog, grid, clip);
      glUniform1i(prog.uniform("u_k0"), k0);
      glUniform1i(prog.uniform("u_step"), 1 << level);
      glUniform1i(prog.uniform("u_step_z"), lod ? 1 << level : bg.depth_step(level));
      glUniform2i(prog.uniform("u_dims"), d.x, d.y);
      glUniform1i(prog.uniform("u_base"), lod ? lod_offsets[level] : offsets[level]);
      if (!lod) {
        glUniform2i(prog.uniform("u_tiles"), bg.tiles_x(), bg.tiles_y());
        glUniform1i(prog.uniform("u_level"), level);
      }
      glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 2, lod ? lod_num.id() : num.id());
      glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 3, lod ? lod_den.id() : den.id());
      for (std::size_t a = lo; a < hi; a += sc.particles->capacity()) {
        const std::size_t b = std::min(hi, a + sc.particles->capacity());
        const std::size_t first = sc.particles->bind(a, b);
        glUniform1i(prog.uniform("u_first"), GLint(first));
        glUniform1i(prog.uniform("u_count"), GLint(b - a));
        const GLuint groups = sc.particles->large() ? GLuint(b - a) : groups_for(b - a);
        glDispatchCompute(groups, GLuint(d.z), 1);
      }
    }
    glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
    // Interpolated particles: the LOD levels summed coarsest first (level P − 1 += the
    // interpolant of level P), then each brick level L gets the interpolant of level L + 1, which
    // by then holds every LOD level above L (the cascade equals direct interpolation from each,
    // lod_upsample.comp).
    if (lod_top > 0) {
      for (int level = lod_top; level >= 2; --level)
        upsample_level(level, lod_num.id(), lod_den.id(), lod_offsets[level - 1], false);
      for (int level = 0; level < lod_top; ++level)
        if (present[level]) upsample_level(level + 1, num.id(), den.id(), offsets[level], true);
      glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 2, num.id());
      glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 3, den.id());
    }
    glFinish();
    resample_s += seconds_since(t0);

    t0 = Clock::now();
    const int in = (slab + 1) % 2, out = slab % 2;  // previous slab's far face, this slab's
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 10, face_num[in]->id());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 11, face_den[in]->id());
    if (slab > 0) {
      stitch[0]->use();
      set_brick_uniforms(*stitch[0], bg, offsets);
      for (int level = 0; level < kLevels; ++level) {
        if (!present[level]) continue;
        const glm::ivec3 d = bg.slab_lattice_dims(level);
        glUniform1i(stitch[0]->uniform("u_level"), level);
        glDispatchCompute(groups_for(std::size_t(d.x) * d.y), 1, 1);
      }
      glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
    }
    stitch[1]->use();
    set_brick_uniforms(*stitch[1], bg, offsets);
    for (int level = kLevels - 2; level >= 0; --level) {
      if (!present[level] ||
          std::none_of(present + level + 1, present + kLevels, [](bool b) { return b; }))
        continue;
      const glm::ivec3 d = bg.slab_lattice_dims(level);
      glUniform1i(stitch[1]->uniform("u_level"), level);
      glUniform1i(stitch[1]->uniform("u_axis"), 0);
      glDispatchCompute(groups_for(std::size_t(bg.tiles_x() + 1) * d.y * d.z), 1, 1);
      glUniform1i(stitch[1]->uniform("u_axis"), 1);
      glDispatchCompute(groups_for(std::size_t(bg.tiles_y() + 1) * d.x * d.z), 1, 1);
      glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
    }
    if (slab + 1 < bg.slabs()) {
      glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 10, face_num[out]->id());
      glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 11, face_den[out]->id());
      stitch[2]->use();
      set_brick_uniforms(*stitch[2], bg, offsets);
      glDispatchCompute(groups_for(face_floats), 1, 1);
      glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
    }
    glFinish();
    stitch_s += seconds_since(t0);

    t0 = Clock::now();
    glBindTextureUnit(0, tf.id());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 5, ray_state.id());
    // The tiles to march: non-empty and with live rays, those with a uniform neighbourhood
    // (every brick beside of the same level or empty) after the others.
    marched.clear();
    uniform_tiles.clear();
    for (int t = 0; t < bg.tile_count(); ++t)
      if (lv[t] != BrickGrid::kEmpty && live[t] > 0)
        (uniform_neighbourhood(bg, lv, t) ? uniform_tiles : marched).push_back(t);
    const std::size_t mixed = marched.size();
    tiles_mixed += mixed;
    marched.insert(marched.end(), uniform_tiles.begin(), uniform_tiles.end());
    tiles_marched += marched.size();
    if (!marched.empty()) {
      glNamedBufferSubData(tile_list.id(), 0, GLsizeiptr(marched.size() * sizeof(GLint)),
                           marched.data());
      glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 12, tile_list.id());
      glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 13, tile_live.id());
      const std::size_t range[3] = {0, mixed, marched.size()};
      for (int uniform = 0; uniform < 2; ++uniform) {
        if (range[uniform] == range[uniform + 1]) continue;
        const Program& prog = *cast[uniform];
        prog.use();
        set_grid_uniforms(prog, grid, clip);
        set_brick_uniforms(prog, bg, offsets);
        set_tf_uniforms(prog, s);
        glUniform1i(prog.uniform("u_k0"), k0);
        set_march_uniforms(prog, grid, s, iso);
        glUniform1i(prog.uniform("u_list_first"), GLint(range[uniform]));
        glDispatchCompute(GLuint(range[uniform + 1] - range[uniform]), 1, 1);
      }
      glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT | GL_BUFFER_UPDATE_BARRIER_BIT);
      glGetNamedBufferSubData(tile_live.id(), 0, GLsizeiptr(live.size() * sizeof(GLint)),
                              live.data());
    }
    raycast_s += seconds_since(t0);
    ++stats.slabs_processed;
    const int last = grid.slices() - 1;
    for (const int t : marched) {
      const int tx = t % bg.tiles_x(), ty = t / bg.tiles_x();
      const int px = std::min(BrickGrid::kTile, grid.columns() - BrickGrid::kTile * tx);
      const int py = std::min(BrickGrid::kTile, grid.rows() - BrickGrid::kTile * ty);
      const int sz = bg.depth_step(lv[t]);
      const int steps = std::min(bg.slab_slices(), std::max(0, last - k0) + sz - 1) / sz;
      samples_bound += std::uint64_t(px) * py * steps;
    }
    if (std::all_of(live.begin(), live.end(), [](GLint n) { return n == 0; })) {
      stats.slabs_skipped += bg.slabs() - slab - 1;
      break;
    }
  }
  rc.egl().check("adaptive grid rendering");

  t0 = Clock::now();
  read_ray_image(ray_state, image);
  stats.particles_resampled = candidates;
  stats.extra["samples_marched_bound"] = samples_bound;
  // Bricks marched (tiles × slabs), and those beside a brick of another level.
  stats.extra["bricks_marched"] = tiles_marched;
  stats.extra["bricks_marched_at_seams"] = tiles_mixed;
  stats.extra["bricks_retired"] = bricks_retired;
  double upload = 0.0;
  std::uint64_t uploaded = 0;
  for (const Scatter& sc : scatters) {
    upload += sc.particles->upload_seconds();
    uploaded += sc.particles->uploaded_particles();
  }
  stats.extra["uploaded_bytes"] = 24 * uploaded;  // pos_h and weights, as slab_march.h counts
  stats.stage_seconds["readback"] = seconds_since(t0);
  stats.stage_seconds["upload"] = upload;
  stats.stage_seconds["setup"] = setup;
  stats.stage_seconds["resample"] = resample_s - upload;
  stats.stage_seconds["stitch"] = stitch_s;
  stats.stage_seconds["raycast"] = raycast_s;
  return image;
}

}  // namespace sphstream::runtime::gl
