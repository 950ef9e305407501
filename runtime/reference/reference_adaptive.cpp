// dvr / iso / mixed on the data-adaptive grid (`--grid adaptive`), in double: the CPU reference
// of runtime/gl/brick_renderer.cpp, discretising exactly as brick_grid.h and brick_march.h say.
//
// Per slab, front to back:
//   1. every non-empty brick's lattice gets the exact field at its vertices (num, den), summed
//      over the brick's tile list in particle order (deterministic);
//   2. its near face takes the previous slab's far face (the field there, continuous across the
//      previous slab's seams), so depth seams are continuous;
//   3. lateral seams: from the coarsest level down, every boundary vertex of a brick that a
//      coarser brick of the slab also contains takes that brick's interpolant (a hanging vertex
//      takes the value of the face it lies on), so the field is continuous across the seam;
//   4. the far face is kept for the next slab, and every ray of the slab's tiles is marched.
// Bricks are stored sparsely (only non-empty ones); shared face vertices are held by each brick.
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "runtime/core/brick_grid.h"
#include "runtime/core/brick_march.h"
#include "runtime/core/compositing.h"
#include "runtime/core/segment_compositing.h"
#include "runtime/core/transfer_function.h"
#include "runtime/reference/column_field.h"
#include "runtime/reference/reference_modes.h"
#include "runtime/reference/reference_renderer.h"

namespace sphstream::runtime {
namespace {

struct Brick {
  int tx = 0, ty = 0, level = BrickGrid::kEmpty;
  std::vector<double> num, den;  // [c][b][a], a fastest
};

class AdaptiveSlab {
 public:
  AdaptiveSlab(const BrickGrid& bg, const ColumnField& field, int s)
      : bg_(bg), field_(field), s_(s), k0_(s * bg.slab_slices()), bricks_(bg.tile_count()) {
    for (int t = 0; t < bg.tile_count(); ++t) {
      Brick& b = bricks_[t];
      b.tx = t % bg.tiles_x();
      b.ty = t / bg.tiles_x();
      b.level = bg.slab_levels(s)[t];
    }
  }

  int k0() const { return k0_; }
  const Brick& brick(int tx, int ty) const { return bricks_[ty * bg_.tiles_x() + tx]; }

  // Adds particle f's exact kernel values at the vertices of a brick-aligned lattice of brick b
  // with lateral step 2^level and depth step sz ((16/2^level + 1)² × (S/sz + 1) vertices) to num,
  // den.
  void add_exact(const Brick& b, const FieldParticle& f, int level, int sz, double* num,
                 double* den) const {
    const PerspectiveGrid& g = bg_.grid();
    const int st = 1 << level, n = bg_.lattice_cells(level), nk = bg_.slab_slices() / sz;
    const double rad = kKernelSupport * f.h, inv_h = 1.0 / f.h;
    const double inv_h3 = inv_h * inv_h * inv_h;
    for (int c = 0; c <= nk; ++c) {
      const double z = g.slice_depth(k0_ + c * sz), dz = z - f.z;
      if (std::fabs(dz) >= rad) continue;
      for (int bj = 0; bj <= n; ++bj) {
        const double dy = g.v(kTile * b.ty + bj * st) * z - f.y;
        for (int ai = 0; ai <= n; ++ai) {
          const double dx = g.u(kTile * b.tx + ai * st) * z - f.x;
          const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
          if (r >= rad) continue;
          const double W = kernel_w(field_.kernel, r * inv_h) * inv_h3;
          const std::size_t v = (std::size_t(c) * (n + 1) + bj) * (n + 1) + ai;
          num[v] += f.q * W;
          if (field_.denominator()) den[v] += f.w * W;
        }
      }
    }
  }

  // Step 1: exact samples at every lattice vertex of the non-empty bricks.
  void resample() {
    tbb::parallel_for(0, bg_.tile_count(), [&](int t) {
      Brick& b = bricks_[t];
      if (b.level == BrickGrid::kEmpty) return;
      const std::size_t nv = bg_.brick_vertices(b.level);
      b.num.assign(nv, 0.0);
      if (field_.denominator()) b.den.assign(nv, 0.0);
      const int n = bg_.lattice_cells(b.level), nk = bg_.depth_cells(b.level);
      std::vector<double> coarse_q, coarse_w;
      for (const std::uint32_t* it = bg_.begin(t); it != bg_.end(t); ++it) {
        if (bg_.slab_lo(*it) > s_ || bg_.slab_hi(*it) < s_) continue;
        const FieldParticle& f = field_.particles[*it];
        const int P = bg_.particle_level(*it);
        if (P <= b.level) {
          add_exact(b, f, b.level, bg_.depth_step(b.level), b.num.data(), b.den.data());
          continue;
        }
        // Interpolated from its exact samples on the brick's level-P lattice (brick_grid.h).
        const std::size_t np = bg_.lod_brick_vertices(P);
        coarse_q.assign(np, 0.0);
        coarse_w.assign(np, 0.0);
        add_exact(b, f, P, 1 << P, coarse_q.data(), coarse_w.data());
        const int ratio = 1 << (P - b.level), nP = bg_.lattice_cells(P);
        const int ratio_z = (1 << P) / bg_.depth_step(b.level), nkP = bg_.slab_slices() >> P;
        for (int c = 0; c <= nk; ++c)
          for (int bj = 0; bj <= n; ++bj)
            for (int ai = 0; ai <= n; ++ai) {
              int A, B, C;
              double fa, fb, fc;
              lattice_coordinate(ai, 0, ratio, nP, A, fa);
              lattice_coordinate(bj, 0, ratio, nP, B, fb);
              lattice_coordinate(c, 0, ratio_z, nkP, C, fc);
              double q = 0.0, w = 0.0;
              for (int corner = 0; corner < 8; ++corner) {
                const int da = corner & 1, db = (corner >> 1) & 1, dc = corner >> 2;
                const double wt =
                    (da ? fa : 1.0 - fa) * (db ? fb : 1.0 - fb) * (dc ? fc : 1.0 - fc);
                if (wt == 0.0) continue;
                const std::size_t v = (std::size_t(C + dc) * (nP + 1) + B + db) * (nP + 1) + A + da;
                q += wt * coarse_q[v];
                w += wt * coarse_w[v];
              }
              const std::size_t v = (std::size_t(c) * (n + 1) + bj) * (n + 1) + ai;
              b.num[v] += q;
              if (field_.denominator()) b.den[v] += w;
            }
      }
    });
  }

  // Step 2: near faces from the previous slab's far face ([j][i] over the padded grid).
  void take_near_face(const std::vector<double>& num, const std::vector<double>& den) {
    const int pc = bg_.padded_columns();
    tbb::parallel_for(0, bg_.tile_count(), [&](int t) {
      Brick& b = bricks_[t];
      if (b.level == BrickGrid::kEmpty) return;
      const int st = 1 << b.level, n = bg_.lattice_cells(b.level);
      for (int bj = 0; bj <= n; ++bj)
        for (int ai = 0; ai <= n; ++ai) {
          const std::size_t f = std::size_t(kTile * b.ty + bj * st) * pc + kTile * b.tx + ai * st;
          b.num[std::size_t(bj) * (n + 1) + ai] = num[f];
          if (field_.denominator()) b.den[std::size_t(bj) * (n + 1) + ai] = den[f];
        }
    });
  }

  // Step 3: lateral seams, coarsest level first.
  void stitch() {
    for (int level = BrickGrid::kMaxLevel - 1; level >= 0; --level)
      tbb::parallel_for(0, bg_.tile_count(), [&](int t) {
        Brick& b = bricks_[t];
        if (b.level != level) return;
        const int st = 1 << level, n = bg_.lattice_cells(level), nk = bg_.depth_cells(level);
        const int sz = bg_.depth_step(level);
        for (int bj = 0; bj <= n; ++bj)
          for (int ai = 0; ai <= n; ++ai) {
            if (ai != 0 && ai != n && bj != 0 && bj != n) continue;
            const int i = kTile * b.tx + ai * st, j = kTile * b.ty + bj * st;
            const Brick* coarse = coarsest_containing(i, j);
            if (!coarse || coarse->level <= level) continue;
            for (int c = 0; c <= nk; ++c) {
              const std::size_t v = (std::size_t(c) * (n + 1) + bj) * (n + 1) + ai;
              double num, den;
              interpolate(*coarse, i, j, k0_ + c * sz, num, den);
              b.num[v] = num;
              if (field_.denominator()) b.den[v] = den;
            }
          }
      });
  }

  // Step 4: the field's sums on the far face, [j][i] over the padded grid.
  void far_face(std::vector<double>& num, std::vector<double>& den) const {
    const int pc = bg_.padded_columns(), pr = bg_.padded_rows();
    num.assign(std::size_t(pc) * pr, 0.0);
    den.assign(num.size(), 0.0);
    const int k1 = k0_ + bg_.slab_slices();
    tbb::parallel_for(0, pr, [&](int j) {
      for (int i = 0; i < pc; ++i) {
        const Brick& b = brick(tile_of_index(i, bg_.tiles_x()), tile_of_index(j, bg_.tiles_y()));
        if (b.level == BrickGrid::kEmpty) continue;
        interpolate(b, i, j, k1, num[std::size_t(j) * pc + i], den[std::size_t(j) * pc + i]);
      }
    });
  }

  // Trilinear interpolant of brick b's sums at full-resolution index (i, j, k).
  void interpolate(const Brick& b, double i, double j, double k, double& num, double& den) const {
    const int st = 1 << b.level, n = bg_.lattice_cells(b.level), nk = bg_.depth_cells(b.level);
    int a, bb, c;
    double fa, fb, fc;
    lattice_coordinate(i, kTile * b.tx, st, n, a, fa);
    lattice_coordinate(j, kTile * b.ty, st, n, bb, fb);
    lattice_coordinate(k, k0_, bg_.depth_step(b.level), nk, c, fc);
    num = den = 0.0;
    for (int corner = 0; corner < 8; ++corner) {
      const int da = corner & 1, db = (corner >> 1) & 1, dc = corner >> 2;
      const double w = (da ? fa : 1.0 - fa) * (db ? fb : 1.0 - fb) * (dc ? fc : 1.0 - fc);
      if (w == 0.0) continue;
      const std::size_t v = (std::size_t(c + dc) * (n + 1) + bb + db) * (n + 1) + a + da;
      num += w * b.num[v];
      if (field_.denominator()) den += w * b.den[v];
    }
  }

  // The field (num/den when normalising) at any point of the slab; 0 in empty bricks.
  double field_at(double i, double j, double k) const {
    const Brick& b = brick(tile_of_index(i, bg_.tiles_x()), tile_of_index(j, bg_.tiles_y()));
    if (b.level == BrickGrid::kEmpty) return 0.0;
    double num, den;
    interpolate(b, i, j, k, num, den);
    return field_value(num, den, field_.normalize);
  }

 private:
  static constexpr int kTile = BrickGrid::kTile;

  // The non-empty brick of the slab containing column (i, j) with the highest level.
  const Brick* coarsest_containing(int i, int j) const {
    const int t = bg_.coarsest_tile_containing(s_, i, j);
    return t < 0 ? nullptr : &bricks_[t];
  }

  const BrickGrid& bg_;
  const ColumnField& field_;
  int s_, k0_;
  std::vector<Brick> bricks_;
};

struct MarchContext {
  const BrickGrid& bg;
  const RenderSettings& s;
  const Classifier& tf;
  const ClipBox& clip;
  bool normalize, coverage;
};

// Marches ray (i, j) through its brick of the slab (brick_march.h).
void march_brick(const MarchContext& c, const AdaptiveSlab& slab, int i, int j, RayState& ray,
                 std::uint64_t& samples, std::vector<IsoCrossing>& crossings) {
  const BrickGrid& bg = c.bg;
  const PerspectiveGrid& g = bg.grid();
  const Brick& b = slab.brick(i / BrickGrid::kTile, j / BrickGrid::kTile);
  if (b.level == BrickGrid::kEmpty) return;
  const int sz = bg.depth_step(b.level);
  // The field and the coverage (1 without RenderSettings::coverage) at lattice slice m.
  auto sample = [&](int m, double& cov) {
    const int k = slab.k0() + m * sz;
    cov = c.coverage ? 0.0 : 1.0;
    if (c.clip.enabled && !c.clip.contains(g.vertex(i, j, k))) return 0.0;
    double num, den;
    slab.interpolate(b, i, j, k, num, den);
    if (c.coverage) cov = den;
    return field_value(num, den, c.normalize);
  };
  samples += march_brick_ray(
      ray, c.s, c.tf, c.coverage, bg, i, j, slab.k0(), b.level, crossings, sample,
      [&](double x, double y, double k) { return slab.field_at(x, y, k); },
      [&](int k) { return g.slice_depth(k); });
}

// What every slab of a frame shares.
struct AdaptiveSetup {
  explicit AdaptiveSetup(const Frame& frame)
      : grid(frame.view, frame.depth.z_near, frame.depth.z_far, 0, 0, frame.depth.z_uniform),
        h(widened_smoothing(frame.particles, grid.kappa(), frame.settings.min_h_cells)),
        bg(grid, frame.particles, h, frame.settings.slab_slices,
           brick_grid_options(frame.settings)),
        field(frame.particles, h, grid, frame.settings.kernel, check(frame),
              frame.settings.coverage && frame.particles.w.size() == frame.particles.size()) {}
  static bool check(const Frame& frame) {
    const bool normalize = frame.settings.field.normalize;
    if (normalize && frame.particles.w.size() != frame.particles.size())
      throw std::invalid_argument("reference renderer: normalising needs the particles' weights w");
    return normalize;
  }
  PerspectiveGrid grid;
  std::vector<double> h;
  BrickGrid bg;
  ColumnField field;
};

// Slab s of the frame, resampled and stitched; its far face left in face_num/face_den.
void build_slab(AdaptiveSlab& as, int s, std::vector<double>& face_num,
                std::vector<double>& face_den) {
  as.resample();
  if (s > 0) as.take_near_face(face_num, face_den);
  as.stitch();
  as.far_face(face_num, face_den);
}

}  // namespace

std::vector<double> reference_adaptive_field(const Frame& frame,
                                             const std::vector<glm::dvec3>& ijk) {
  std::vector<double> out(ijk.size(), 0.0);
  if (frame.depth.empty || frame.particles.size() == 0) return out;
  const AdaptiveSetup a(frame);
  std::vector<bool> done(ijk.size(), false);
  std::vector<double> face_num, face_den;
  const int S = a.bg.slab_slices();
  for (int s = 0; s < a.bg.slabs(); ++s) {
    AdaptiveSlab as(a.bg, a.field, s);
    build_slab(as, s, face_num, face_den);
    for (std::size_t n = 0; n < ijk.size(); ++n)
      if (!done[n] && ijk[n].z >= s * S && ijk[n].z <= (s + 1) * S) {
        out[n] = as.field_at(ijk[n].x, ijk[n].y, ijk[n].z);
        done[n] = true;
      }
  }
  return out;
}

RenderResult render_adaptive_reference(const Frame& frame) {
  using Clock = std::chrono::steady_clock;
  auto t0 = Clock::now();
  const RenderSettings& s = frame.settings;
  const AdaptiveSetup setup(frame);
  const PerspectiveGrid& grid = setup.grid;
  const BrickGrid& bg = setup.bg;
  const ColumnField& field = setup.field;
  const bool normalize = field.normalize;
  const Classifier tf(s);
  const MarchContext ctx{bg, s, tf, frame.particles.clip, normalize, field.coverage};
  RenderResult result;
  result.image = Image(grid.columns(), grid.rows(), 4);
  std::vector<RayState> rays(std::size_t(grid.columns()) * grid.rows());
  RenderStats& st = result.stats;
  st.stage_seconds["setup"] = std::chrono::duration<double>(Clock::now() - t0).count();

  std::vector<double> face_num, face_den;
  std::atomic<std::uint64_t> samples{0};
  double resample_s = 0.0, raycast_s = 0.0;
  int processed = 0;
  for (int slab = 0; slab < bg.slabs(); ++slab) {
    t0 = Clock::now();
    AdaptiveSlab as(bg, field, slab);
    build_slab(as, slab, face_num, face_den);
    resample_s += std::chrono::duration<double>(Clock::now() - t0).count();
    t0 = Clock::now();
    std::atomic<bool> active{false};
    tbb::parallel_for(0, grid.rows(), [&](int j) {
      std::uint64_t local = 0;
      bool any = false;
      std::vector<IsoCrossing> crossings;
      for (int i = 0; i < grid.columns(); ++i) {
        RayState& ray = rays[std::size_t(j) * grid.columns() + i];
        if (ray.transmittance < s.min_transmittance) continue;
        march_brick(ctx, as, i, j, ray, local, crossings);
        any = any || ray.transmittance >= s.min_transmittance;
      }
      samples += local;
      if (any) active = true;
    });
    raycast_s += std::chrono::duration<double>(Clock::now() - t0).count();
    ++processed;
    if (!active) break;
  }
  for (int j = 0; j < grid.rows(); ++j)
    for (int i = 0; i < grid.columns(); ++i) {
      const RayState& ray = rays[std::size_t(j) * grid.columns() + i];
      result.image.at(i, j, 0) = float(ray.r);
      result.image.at(i, j, 1) = float(ray.g);
      result.image.at(i, j, 2) = float(ray.b);
      result.image.at(i, j, 3) = float(1.0 - ray.transmittance);
    }
  describe_adaptive_frame(bg, resample_s, raycast_s, processed, samples, st);
  return result;
}

}  // namespace sphstream::runtime
