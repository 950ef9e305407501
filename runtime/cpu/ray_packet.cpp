// A tile's rays marched through their brick together (ray_packet.h).
#include "runtime/cpu/ray_packet.h"

#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>

#include "runtime/core/brick_march.h"
#include "runtime/core/compositing.h"
#include "runtime/core/grid_samples.h"
#include "runtime/core/segment_compositing.h"
#include "runtime/cpu/fast_math.h"
#include "runtime/core/simd.h"

namespace sphstream::runtime::cpu {
namespace {

constexpr int kLanes = BrickGrid::kTile * BrickGrid::kTile;

// The tile's marching rays, one lane each; every array starts 32-byte aligned (n is last).
struct alignas(32) Lanes {
  std::int32_t off[kLanes];  // lattice column of the ray in the brick
  float w00[kLanes], w10[kLanes], w01[kLanes], w11[kLanes];  // its bilinear weights
  float dlen[kLanes];                                        // |d|, segment length per unit depth
  float r[kLanes], g[kLanes], b[kLanes], a[kLanes];
  float sa[kLanes], ca[kLanes], sb[kLanes], cb[kLanes], s_before[kLanes];
  float live[kLanes];   // 1 while the ray is above the transmittance floor, else 0
  float cross[kLanes];  // 1 where the segment crosses an iso value
  std::int32_t pixel[kLanes], i[kLanes], j[kLanes];
  int n = 0;
};

// The field and the coverage at lattice slice m of brick v for lanes [0, n), without the clip
// box; kDen: the brick holds den, kNormalize: field = num/den (0 where den = 0), kCoverage: the
// coverage is den (else 1).
// (The lattice comes as restrict parameters, so that GCC may vectorise the gathers.)
template <bool kDen, bool kNormalize, bool kCoverage>
SPHSTREAM_INLINE void sample_lanes(const float* __restrict num, const float* __restrict den,
                                   int row, const Lanes& L, int n, float* __restrict field,
                                   float* __restrict cov) {
  for (int q = 0; q < n; ++q) {
    const int o = L.off[q];
    const float w00 = L.w00[q], w10 = L.w10[q], w01 = L.w01[q], w11 = L.w11[q];
    const float nu = w00 * num[o] + w10 * num[o + 1] + w01 * num[o + row] + w11 * num[o + row + 1];
    const float de =
        kDen ? w00 * den[o] + w10 * den[o + 1] + w01 * den[o + row] + w11 * den[o + row + 1] : 0.0f;
    field[q] = kNormalize ? (de > 0.0f ? nu / (de > 0.0f ? de : 1.0f) : 0.0f) : nu;
    cov[q] = kCoverage ? de : 1.0f;
  }
}

// Lane q's field at lattice slice m (clip box included), for the normals of crossings.
float lane_field(const TileMarcher& c, const CpuSlab::View& v, const Lanes& L, int q, int m) {
  if (c.clip.enabled &&
      !c.clip.contains(c.bg.grid().vertex(L.i[q], L.j[q], c.slab.k0() + m * v.depth_step)))
    return 0.0f;
  const std::size_t at = std::size_t(m) * v.slice + std::size_t(L.off[q]), row = v.row;
  auto bilinear = [&](const float* f) {
    return L.w00[q] * f[at] + L.w10[q] * f[at + 1] + L.w01[q] * f[at + row] +
           L.w11[q] * f[at + row + 1];
  };
  return float(field_value(bilinear(v.num), v.den ? bilinear(v.den) : 0.0f, c.normalize));
}

SPHSTREAM_INLINE void sample_slice(const TileMarcher& c, const CpuSlab::View& v, Lanes& L, int m,
                                   float* field, float* cov) {
  const int n = L.n, row = int(v.row);
  const std::size_t at = std::size_t(m) * v.slice;
  const float* num = v.num + at;
  const float* den = v.den ? v.den + at : num;
  if (!v.den)
    sample_lanes<false, false, false>(num, den, row, L, n, field, cov);
  else if (c.normalize && c.coverage)
    sample_lanes<true, true, true>(num, den, row, L, n, field, cov);
  else if (c.normalize)
    sample_lanes<true, true, false>(num, den, row, L, n, field, cov);
  else if (c.coverage)
    sample_lanes<true, false, true>(num, den, row, L, n, field, cov);
  else
    sample_lanes<true, false, false>(num, den, row, L, n, field, cov);
  // Outside the clip box a sample is 0, with coverage 0 (1 without coverage), as in the
  // reference.
  if (c.clip.enabled)
    for (int q = 0; q < n; ++q)
      if (!c.clip.contains(c.bg.grid().vertex(L.i[q], L.j[q], c.slab.k0() + m * v.depth_step))) {
        field[q] = 0.0f;
        cov[q] = c.coverage ? 0.0f : 1.0f;
      }
}

// Segment [sa, sb] of every live lane without a crossing: emission-absorption at the mean value
// (compositing.glsl's composite_segment, with fast_math.h's 1 − e^{−τ}). The tables come as
// restrict parameters: GCC vectorises the gathers from them only when it knows that the lanes'
// stores cannot alias them (restrict on local pointers is not enough).
template <bool kLog, bool kCoverage>
SPHSTREAM_INLINE void composite_volume(const TileMarcher& c, Lanes& L, float depth_span,
                                       const float* __restrict tr, const float* __restrict tg,
                                       const float* __restrict tb, const float* __restrict ta) {
  const int entries = int(c.table_a.size());
  const float last_entry = float(entries - 1);
  const float scale = c.coordinate_scale, offset = c.coordinate_offset;
  const float emission = c.emission, absorption = c.absorption;
  const float inv_full = float(1.0 / kCoverageFull);
  const int n = L.n;
  for (int q = 0; q < n; ++q) {
    const float mean = 0.5f * (L.sa[q] + L.sb[q]);
    // The transfer-function coordinate, clamped to [0, 1] (a log of a value <= 0 lands on 0).
    float t = kLog ? (mean > 0.0f ? fast_log(mean) : -1e30f) : mean;
    t = t * scale + offset;
    t = t > 0.0f ? (t < 1.0f ? t : 1.0f) : 0.0f;
    const float x = t * last_entry;
    const int e0 = int(x);
    const int e = e0 < entries - 2 ? e0 : entries - 2;
    const float f = x - float(e);
    float alpha = ta[e] + f * (ta[e + 1] - ta[e]);
    if (kCoverage) {
      float cx = 0.5f * (L.ca[q] + L.cb[q]) * inv_full;
      cx = cx > 0.0f ? (cx < 1.0f ? cx : 1.0f) : 0.0f;
      alpha *= cx * cx * (3.0f - 2.0f * cx);
    }
    const float sigma = absorption * alpha, length = L.dlen[q] * depth_span;
    const float om = one_minus_exp_neg(sigma * length);  // 1 − e^{−τ}
    const float weight = sigma > 0.0f ? om / (sigma > 0.0f ? sigma : 1.0f) : length;
    const float gate = L.live[q] * (1.0f - L.cross[q]);  // 1 or 0: live, no crossing
    const float T = gate * (1.0f - L.a[q]);
    const float k = T * emission * alpha * weight;
    L.r[q] += k * (tr[e] + f * (tr[e + 1] - tr[e]));
    L.g[q] += k * (tg[e] + f * (tg[e + 1] - tg[e]));
    L.b[q] += k * (tb[e] + f * (tb[e + 1] - tb[e]));
    L.a[q] += T * om;
  }
}

// Lane q's segment m (from slice ka of the brick of level `level`), which crosses an iso value:
// composited in double by the reference's composite_ray_segment.
void composite_crossing(const TileMarcher& c, const CpuSlab::View& v, Lanes& L, int q, int m,
                        int ka, std::vector<IsoCrossing>& crossings) {
  const PerspectiveGrid& g = c.bg.grid();
  const int i = L.i[q], j = L.j[q], k0 = c.slab.k0(), sz = v.depth_step;
  const glm::dvec3 d{g.u(i), g.v(j), 1.0};
  const double dlen = glm::length(d);
  RayState ray{L.r[q], L.g[q], L.b[q], 1.0 - double(L.a[q])};
  const SegmentEnds e{L.sa[q], L.sb[q], L.ca[q], L.cb[q],
                      dlen * (c.slab.depth(ka + sz - k0) - c.slab.depth(ka - k0))};
  auto field_at = [&](double x, double y, double k) {
    float num, den;
    c.slab.sums_at(x, y, k, num, den);
    return field_value(num, den, c.normalize);
  };
  auto after = [&]() -> double { return lane_field(c, v, L, q, m + 1); };
  SegmentGradient normal(c.bg, i, j, ka, v.level, m, v.depth_cells, L.s_before[q], L.sa[q], L.sb[q],
                         field_at, after);
  composite_ray_segment(ray, c.s, c.tf, c.coverage, e, d / dlen, crossings, normal,
                        [](double, double) {});
  L.r[q] = float(ray.r);
  L.g[q] = float(ray.g);
  L.b[q] = float(ray.b);
  L.a[q] = float(1.0 - ray.transmittance);
}

// The march of brick_march.h's march_brick_ray, lane-parallel; returns the samples taken.
SPHSTREAM_VECTOR_CLONES
std::uint64_t march_lanes(const TileMarcher& c, const CpuSlab::View& v, Lanes& L) {
  const RenderSettings& s = c.s;
  const bool volume = s.mode == RenderMode::Dvr || s.mode == RenderMode::Mixed;
  const bool surfaces = s.mode == RenderMode::Iso || s.mode == RenderMode::Mixed;
  const int k0 = c.slab.k0(), sz = v.depth_step, nk = v.depth_cells;
  const int last = c.bg.grid().slices() - 1;
  std::vector<IsoCrossing> crossings;
  std::uint64_t samples = 0;
  sample_slice(c, v, L, 0, L.sa, L.ca);
  std::copy(L.sa, L.sa + L.n, L.s_before);
  std::fill(L.cross, L.cross + L.n, 0.0f);
  for (int m = 1; m <= nk; ++m) {
    const int ka = k0 + (m - 1) * sz;
    if (ka >= last) break;
    sample_slice(c, v, L, m, L.sb, L.cb);
    bool any_cross = false;
    if (surfaces) {
      for (int q = 0; q < L.n; ++q) L.cross[q] = 0.0f;
      for (double value : s.iso_values) {
        const float iso = float(value);
        for (int q = 0; q < L.n; ++q) {
          const float lo = L.sa[q] - iso, hi = L.sb[q] - iso;
          const bool crosses = ((lo < 0.0f) & (hi >= 0.0f)) | ((lo > 0.0f) & (hi <= 0.0f));
          L.cross[q] = crosses ? 1.0f : L.cross[q];
        }
      }
      float crossed = 0.0f;
      for (int q = 0; q < L.n; ++q) crossed += L.cross[q] * L.live[q];
      any_cross = crossed > 0.0f;
    }
    if (volume) {
      const float span = float(c.slab.depth(ka + sz - k0) - c.slab.depth(ka - k0));
      const float *tr = c.table_r.data(), *tg = c.table_g.data(), *tb = c.table_b.data(),
                  *ta = c.table_a.data();
      if (c.tf.log_scale())
        c.coverage ? composite_volume<true, true>(c, L, span, tr, tg, tb, ta)
                   : composite_volume<true, false>(c, L, span, tr, tg, tb, ta);
      else
        c.coverage ? composite_volume<false, true>(c, L, span, tr, tg, tb, ta)
                   : composite_volume<false, false>(c, L, span, tr, tg, tb, ta);
    }
    if (any_cross)
      for (int q = 0; q < L.n; ++q)
        if (L.cross[q] > 0.0f && L.live[q] > 0.0f) composite_crossing(c, v, L, q, m, ka, crossings);
    float live = 0.0f, marched = 0.0f;
    const float floor = c.min_transmittance;
    for (int q = 0; q < L.n; ++q) {
      marched += L.live[q];
      L.s_before[q] = L.sa[q];
      L.sa[q] = L.sb[q];
      L.ca[q] = L.cb[q];
      L.live[q] = (1.0f - L.a[q] < floor) ? 0.0f : L.live[q];
      live += L.live[q];
    }
    samples += std::uint64_t(marched);
    if (live == 0.0f) break;
  }
  return samples;
}

}  // namespace

TileMarcher::TileMarcher(const BrickGrid& bg, const CpuSlab& slab, const RenderSettings& s,
                         const Classifier& tf, const ClipBox& clip, bool normalize, bool coverage)
    : bg(bg),
      slab(slab),
      s(s),
      tf(tf),
      clip(clip),
      normalize(normalize),
      coverage(coverage),
      emission(float(s.emission)),
      absorption(float(s.absorption)),
      min_transmittance(float(s.min_transmittance)),
      coordinate_scale(float(1.0 / tf.span())),
      coordinate_offset(float(-tf.lo() / tf.span())) {
  const std::vector<float>& baked = tf.baked();
  for (std::size_t e = 0; e < baked.size() / 4; ++e) {
    table_r.push_back(baked[4 * e]);
    table_g.push_back(baked[4 * e + 1]);
    table_b.push_back(baked[4 * e + 2]);
    table_a.push_back(baked[4 * e + 3]);
  }
  const PerspectiveGrid& g = bg.grid();
  for (int i = 0; i < g.columns(); ++i) dir_u.push_back(float(g.u(i)));
  for (int j = 0; j < g.rows(); ++j) dir_v.push_back(float(g.v(j)));
  for (int level = 0; level <= BrickGrid::kMaxLevel; ++level)
    for (int x = 0; x < BrickGrid::kTile; ++x) {
      double t;
      lattice_coordinate(x, 0, 1 << level, bg.lattice_cells(level), lattice[level][x].cell, t);
      lattice[level][x].fraction = float(t);
    }
}

std::uint64_t TileMarcher::march(int tx, int ty, Image& rays, bool& live) const {
  const CpuSlab::View v = slab.brick(tx, ty);
  const PerspectiveGrid& g = bg.grid();
  constexpr int kTile = BrickGrid::kTile;
  const int i1 = std::min(kTile * (tx + 1), g.columns()), j1 = std::min(kTile * (ty + 1), g.rows());
  Lanes L;
  for (int j = kTile * ty; j < j1; ++j)
    for (int i = kTile * tx; i < i1; ++i) {
      const std::size_t p = 4 * (std::size_t(j) * g.columns() + i);
      if (1.0f - rays.pixels[p + 3] < min_transmittance) continue;
      live = true;
      if (v.level == BrickGrid::kEmpty) continue;
      const LatticeCoordinate ca = lattice[v.level][i - kTile * tx];
      const LatticeCoordinate cb = lattice[v.level][j - kTile * ty];
      const float fa = ca.fraction, fb = cb.fraction;
      const int q = L.n++;
      L.off[q] = std::int32_t(std::size_t(cb.cell) * v.row + ca.cell);
      L.w00[q] = (1 - fa) * (1 - fb);
      L.w10[q] = fa * (1 - fb);
      L.w01[q] = (1 - fa) * fb;
      L.w11[q] = fa * fb;
      L.dlen[q] = std::sqrt(dir_u[i] * dir_u[i] + dir_v[j] * dir_v[j] + 1.0f);
      L.r[q] = rays.pixels[p];
      L.g[q] = rays.pixels[p + 1];
      L.b[q] = rays.pixels[p + 2];
      L.a[q] = rays.pixels[p + 3];
      L.live[q] = 1.0f;
      L.pixel[q] = std::int32_t(p);
      L.i[q] = i;
      L.j[q] = j;
    }
  if (L.n == 0) return 0;
  const std::uint64_t samples = march_lanes(*this, v, L);
  live = false;
  for (int q = 0; q < L.n; ++q) {
    const std::size_t p = std::size_t(L.pixel[q]);
    rays.pixels[p] = L.r[q];
    rays.pixels[p + 1] = L.g[q];
    rays.pixels[p + 2] = L.b[q];
    rays.pixels[p + 3] = L.a[q];
    live = live || L.live[q] > 0.0f;
  }
  return samples;
}

}  // namespace sphstream::runtime::cpu
