// Ray marching through the bricks of the data-adaptive grid (brick_grid.h), the formulas both
// renderers use (shaders/raymarch_bricks.comp mirrors them).
//
// Ray (i, j) crosses the bricks of its tile front to back. In a brick of level L (lateral step
// st = 2^L, depth step sz = BrickGrid::depth_step(L), finer than st by depth_finer levels, at
// most every slice) it takes samples at the lattice slices k = k0 + m·sz, m = 0 … S/sz (stopping
// after the first segment that reaches slice slices − 1), each the bilinear interpolant of the
// brick's lattice at
// ((i − 16tx)/st, (j − 16ty)/st); the field is num/den of the interpolated sums when normalising.
// Segments [k − sz, k] are composited as compositing.h does for the full grid (coverage fade and
// Blinn–Phong included), with length |d|·(z(k) − z(k − st)); empty bricks are skipped (the field is
// 0 on them, faces included, so a ray re-enters the next brick at its own first sample without a
// gap).
//
// Iso normals are evaluated only where a segment crosses an iso value (no gradients elsewhere):
// at fraction f between samples a = k − sz and b = k, the index-space gradient is
//     g_i = (1 − f)·D_i(a) + f·D_i(b),  D_i(k) = (F(i + st, j, k) − F(i − st, j, k)) / (2 st)
// (one-sided where i ± st leaves the padded grid), g_j likewise, and g_k the same blend of the
// depth differences (s(k + sz) − s(k − sz))/(2 sz) of the ray's samples (one-sided at the brick's
// near and far faces), all as the full grid's central differences are at level 0; mapped to view
// space through J^{-T} at
// (i, j, a + f·sz). F(x) is the adaptive field at any point of the slab: the interpolant of the
// brick containing x (0 in an empty brick).
#pragma once

#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "runtime/core/brick_grid.h"
#include "runtime/core/segment_compositing.h"

namespace sphstream::runtime {

// Local lattice coordinate of full-resolution index x in a brick starting at `origin` with step
// st and `cells` cells, as cell index c ∈ [0, cells − 1] and fraction t ∈ [0, 1].
inline void lattice_coordinate(double x, int origin, int st, int cells, int& c, double& t) {
  const double u = (x - origin) / st;
  c = std::clamp(int(std::floor(u)), 0, cells - 1);
  t = std::clamp(u - c, 0.0, 1.0);
}

// Tile of full-resolution index x (clamped to the grid's tiles).
inline int tile_of_index(double x, int tiles) {
  return std::clamp(int(std::floor(x / BrickGrid::kTile)), 0, tiles - 1);
}

// Index-space lateral differences D_i, D_j of the adaptive field F = field_at(x, y, k) at
// (i, j, k) with step st: central, one-sided where i ± st leaves the padded grid.
template <class FieldAt>
glm::dvec2 lateral_difference(const BrickGrid& bg, int i, int j, double k, int st,
                              FieldAt&& field_at) {
  auto diff = [&](int x, int limit, auto&& at) {
    const bool lo = x - st >= 0, hi = x + st <= limit;
    if (lo && hi) return (at(x + st) - at(x - st)) / (2.0 * st);
    if (hi) return (at(x + st) - at(x)) / double(st);
    if (lo) return (at(x) - at(x - st)) / double(st);
    return 0.0;
  };
  const double di = diff(i, bg.padded_columns() - 1, [&](int x) { return field_at(x, j, k); });
  const double dj = diff(j, bg.padded_rows() - 1, [&](int y) { return field_at(i, y, k); });
  return {di, dj};
}

// The view-space gradient at fraction f of the segment [ka, kb = ka + sz] of ray (i, j), the
// m-th (1 … nk) of its brick of level `level`, as above: s_before, sa, sb the ray's samples at
// ka − sz, ka and kb (s_before = sa when m = 1), after() the one at kb + sz (asked for only when
// m < nk), field_at(x, y, k) the adaptive field anywhere in the slab. The differences are taken
// at the first call, so a segment without a crossing costs nothing.
template <class FieldAt, class After>
class SegmentGradient {
 public:
  SegmentGradient(const BrickGrid& bg, int i, int j, int ka, int level, int m, int nk,
                  double s_before, double sa, double sb, FieldAt& field_at, After& after)
      : bg_(bg),
        i_(i),
        j_(j),
        ka_(ka),
        st_(1 << level),
        sz_(bg.depth_step(level)),
        m_(m),
        nk_(nk),
        s_before_(s_before),
        sa_(sa),
        sb_(sb),
        field_at_(field_at),
        after_(after) {}

  glm::dvec3 operator()(double f) {
    if (!ready_) {
      da_ = lateral_difference(bg_, i_, j_, ka_, st_, field_at_);
      db_ = lateral_difference(bg_, i_, j_, ka_ + sz_, st_, field_at_);
      // Depth differences at both samples: central inside the brick, one-sided at its faces.
      dka_ = m_ > 1 ? (sb_ - s_before_) / (2.0 * sz_) : (sb_ - sa_) / sz_;
      dkb_ = m_ < nk_ ? (after_() - sa_) / (2.0 * sz_) : (sb_ - sa_) / sz_;
      ready_ = true;
    }
    const glm::dvec2 gl = (1.0 - f) * da_ + f * db_;
    const glm::dvec3 gi{gl.x, gl.y, (1.0 - f) * dka_ + f * dkb_};
    return glm::inverse(glm::transpose(bg_.grid().jacobian(i_, j_, ka_ + f * sz_))) * gi;
  }

 private:
  const BrickGrid& bg_;
  int i_, j_, ka_, st_, sz_, m_, nk_;
  double s_before_, sa_, sb_;
  FieldAt& field_at_;
  After& after_;
  bool ready_ = false;
  glm::dvec2 da_{0.0}, db_{0.0};
  double dka_ = 0.0, dkb_ = 0.0;
};

// One ray's march through its brick of a slab, as above, the loop both CPU renderers run
// (reference_adaptive.cpp in double, cpu_volume.cpp over float lattices). The brick has level
// `level`, depth step sz and nk depth cells from slice k0; sample(m, cov) is the field (and
// coverage) at its lattice slice m on this ray, field_at(x, y, k) the adaptive field anywhere in
// the slab, depth(k) the depth of slice k. Returns the samples taken.
template <class Sample, class FieldAt, class Depth>
std::uint64_t march_brick_ray(RayState& ray, const RenderSettings& s, const Classifier& tf,
                              bool coverage, const BrickGrid& bg, int i, int j, int k0, int level,
                              std::vector<IsoCrossing>& crossings, Sample&& sample,
                              FieldAt&& field_at, Depth&& depth) {
  const PerspectiveGrid& g = bg.grid();
  const int sz = bg.depth_step(level), nk = bg.depth_cells(level);
  const int last = g.slices() - 1;
  const glm::dvec3 d{g.u(i), g.v(j), 1.0};
  const double dlen = glm::length(d);
  std::uint64_t samples = 0;
  double ca;
  double sa = sample(0, ca);
  double s_before = sa;  // the sample before sa (sa itself at the brick's first slice)
  for (int m = 1; m <= nk; ++m) {
    const int ka = k0 + (m - 1) * sz, kb = ka + sz;
    if (ka >= last) break;
    double cb;
    const double sb = sample(m, cb);
    ++samples;
    const SegmentEnds e{sa, sb, ca, cb, dlen * (depth(kb) - depth(ka))};
    auto after = [&] {
      double c_after;
      return sample(m + 1, c_after);
    };
    SegmentGradient normal(bg, i, j, ka, level, m, nk, s_before, sa, sb, field_at, after);
    composite_ray_segment(ray, s, tf, coverage, e, d / dlen, crossings, normal,
                          [](double, double) {});
    s_before = sa;
    sa = sb;
    ca = cb;
    if (ray.transmittance < s.min_transmittance) break;
  }
  return samples;
}

}  // namespace sphstream::runtime
