// One slab of the adaptive grid in float (cpu_bricks.h).
#include "runtime/cpu/cpu_bricks.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <vector>

#include "runtime/core/brick_march.h"
#include "runtime/core/simd.h"

namespace sphstream::runtime::cpu {
namespace {

// A lattice row holds cells + kLanes floats: a particle's row loop runs over whole chunks of
// kLanes vertices from its first vertex a0 <= cells, so it never leaves the row; the vertices it
// passes beyond the support get W = 0, those beyond the row's end are padding nobody reads.
constexpr int kLanes = 8;
constexpr int kLevels = BrickGrid::kMaxLevel + 1;

// floor/ceil of a lattice coordinate clamped to [lo, hi] (far-off particles give huge ones).
SPHSTREAM_INLINE int floor_index(double x, int lo, int hi) {
  return int(std::clamp(std::floor(x), double(lo - 1), double(hi)));
}
SPHSTREAM_INLINE int ceil_index(double x, int lo, int hi) {
  return int(std::clamp(std::ceil(x), double(lo), double(hi + 1)));
}

// The kernel profiles of kernel.h in float without their norms (folded into qw, ww), branch-free
// so that the row loops vectorise; 0 for q >= 2.
struct M4 {
  static constexpr double kNorm = 1.0 / std::numbers::pi;
  SPHSTREAM_INLINE static float w(float q) {
    const float t = std::max(2.0f - q, 0.0f);
    const float inner = 1.0f - q * q * (1.5f - 0.75f * q);
    return q < 1.0f ? inner : 0.25f * t * t * t;
  }
};
struct Wendland2 {
  static constexpr double kNorm = 21.0 / (16.0 * std::numbers::pi);
  SPHSTREAM_INLINE static float w(float q) {
    const float t = std::max(1.0f - 0.5f * q, 0.0f);
    const float t2 = t * t;
    return t2 * t2 * (1.0f + 2.0f * q);
  }
};

// Adds one particle's kernel to `chunks` chunks of a row: vertex a at X = x0 + a·dx (in units of
// h), the row's squared offset yz2 = (dy² + dz²)/h².
template <class K, bool kDen>
SPHSTREAM_INLINE void add_row(float* __restrict num, float* __restrict den, int chunks, float x0,
                              float dx, float yz2, float qw, float ww) {
  // One flat loop: with a loop over chunks around one over lanes GCC vectorised the outer one,
  // eight chunks at a time, and rows of one or two chunks ran its scalar remainder.
  const int n = chunks * kLanes;
  for (int a = 0; a < n; ++a) {
    const float x = x0 + float(a) * dx;
    const float w = K::w(std::sqrt(x * x + yz2));
    num[a] += qw * w;
    if constexpr (kDen) den[a] += ww * w;
  }
}

// A brick-aligned lattice (the brick's own, or a level-P lattice of its particle LOD) and where
// its sums go.
struct Lattice {
  int i0, j0;       // full-resolution index of local vertex (0, 0)
  int st;           // lateral step 2^level
  int cells;        // lateral cells
  int depth_cells;  // slices − 1
  int depth_step;   // in slices
  int c_first;      // first slice resampled (1 when the near face comes from the last slab)
  std::size_t row, slice;
  float *num, *den;
};

struct SlabGeometry {
  const PerspectiveGrid& grid;
  int k0;
  const double* z;  // slice depths k0 … k0 + S
};

// Per slice c in [c_lo, c_hi] of a particle at (px, py, pz) with support radius² rad2 and 1/h
// = ih: the rows b with |dy(b)| < rc, dy(b) = d0 + b·e (e < 0), and the columns a with
// |dx(a)| < rc, dx(a) = f0 + a·gx, rc the radius of the support's disc in the slice — the box
// around the disc (its corners cost a few lanes of W = 0; bounding each row instead cost more
// than it saved) — and the row loop's offsets in units of h. In double, so that depths of 1e8
// lose nothing; the disc is empty where a_lo > a_hi. The arrays are the per-slice inputs (z, …,
// inv_gx) and outputs (b_lo, …, dz2), restrict parameters, so that GCC runs the loop as vector
// code, one slice per lane (a particle meets 7-8 slices of the dam break's lattices, and the scalar
// set-up was 40 % of the time).
SPHSTREAM_INLINE void slice_discs(int c_lo, int c_hi, int cells, double px, double py, double pz,
                                  double rad2, double ih, double ih2, const double* __restrict z,
                                  const double* __restrict v0z, const double* __restrict e,
                                  const double* __restrict inv_e, const double* __restrict u0z,
                                  const double* __restrict gx, const double* __restrict inv_gx,
                                  int* __restrict b_lo, int* __restrict b_hi, int* __restrict a_lo,
                                  int* __restrict a_hi, float* __restrict x0, float* __restrict fdx,
                                  float* __restrict fe, float* __restrict fd0,
                                  float* __restrict dz2) {
  // floor_index and ceil_index without their branches.
  const double lo = -1.0, hi = double(cells) + 1.0;
  auto fl = [&](double x) { return int(std::min(std::max(std::floor(x), lo), hi - 1.0)); };
  auto ce = [&](double x) { return int(std::min(std::max(std::ceil(x), lo + 1.0), hi)); };
  for (int c = c_lo; c <= c_hi; ++c) {
    const double dz = z[c] - pz, rc2 = rad2 - dz * dz;
    const double rc = std::sqrt(std::max(rc2, 0.0));
    const double d0 = v0z[c] - py, f0 = u0z[c] - px;
    b_lo[c] = ce((rc - d0) * inv_e[c]);
    b_hi[c] = fl((-rc - d0) * inv_e[c]);
    const int first = ce((-rc - f0) * inv_gx[c]);
    a_lo[c] = first;
    a_hi[c] = rc2 > 0.0 ? fl((rc - f0) * inv_gx[c]) : -1;  // empty outside the support
    x0[c] = float((f0 + first * gx[c]) * ih), fdx[c] = float(gx[c] * ih);
    fe[c] = float(e[c] * ih), fd0[c] = float(d0 * ih), dz2[c] = float(dz * dz * ih2);
  }
}

// Adds particles [first, last) of the tile's active list (those whose level passes `take`) to
// lattice L, each exactly at the vertices its support meets.
template <class K, bool kDen, class Take>
SPHSTREAM_INLINE void scatter(const SlabGeometry& sg, const BrickParticles& p, const BrickGrid& bg,
                              const std::uint32_t* first, const std::uint32_t* last,
                              const Lattice& L, Take&& take) {
  const PerspectiveGrid& g = sg.grid;
  const double u0 = g.u(L.i0), du = g.u(L.i0 + L.st) - u0;
  const double v0 = g.v(L.j0), dv = g.v(L.j0 + L.st) - v0;  // < 0
  // Per lattice slice, one array per quantity (so that slice_discs runs as vector code): its
  // depth, the view-space offsets of local row and column 0 there, one lattice step in rows (e)
  // and columns (gx) and their reciprocals (no division per particle); then what slice_discs
  // makes of them for the particle at hand.
  struct Slices {
    std::vector<double> z, v0z, e, inv_e, u0z, gx, inv_gx;
    std::vector<int> b_lo, b_hi, a_lo, a_hi;
    std::vector<float> x0, fdx, fe, fd0, dz2;
  };
  static thread_local Slices sl;  // one allocation per thread, not per call
  const std::size_t ns = L.depth_cells + 1;
  for (auto* v : {&sl.z, &sl.v0z, &sl.e, &sl.inv_e, &sl.u0z, &sl.gx, &sl.inv_gx}) v->resize(ns);
  for (auto* v : {&sl.x0, &sl.fdx, &sl.fe, &sl.fd0, &sl.dz2}) v->resize(ns);
  for (auto* v : {&sl.b_lo, &sl.b_hi, &sl.a_lo, &sl.a_hi}) v->resize(ns);
  for (int c = L.c_first; c <= L.depth_cells; ++c) {
    const double zc = sg.z[c * L.depth_step];
    sl.z[c] = zc, sl.v0z[c] = v0 * zc, sl.e[c] = dv * zc, sl.inv_e[c] = 1.0 / (dv * zc);
    sl.u0z[c] = u0 * zc, sl.gx[c] = du * zc, sl.inv_gx[c] = 1.0 / (du * zc);
  }
  const double k0 = sg.k0, inv_step = 1.0 / L.depth_step;
  const int cells = L.cells;
  for (const std::uint32_t* it = first; it != last; ++it) {
    const std::uint32_t n = *it;
    if (!take(bg.particle_level(n))) continue;
    const double px = p.x[n], py = p.y[n], pz = p.z[n], rad = p.support[n];
    const double rad2 = rad * rad, ih = p.inv_h[n], ih2 = ih * ih;
    const float qw = p.qw[n], ww = p.ww[n];
    // The lattice slices its depth extent may reach (one of slack each side against rounding).
    const int c_lo = ceil_index((p.k_lo[n] - k0) * inv_step - 1.0, L.c_first, L.depth_cells);
    const int c_hi = floor_index((p.k_hi[n] - k0) * inv_step + 1.0, L.c_first, L.depth_cells);
    slice_discs(c_lo, c_hi, cells, px, py, pz, rad2, ih, ih2, sl.z.data(), sl.v0z.data(),
                sl.e.data(), sl.inv_e.data(), sl.u0z.data(), sl.gx.data(), sl.inv_gx.data(),
                sl.b_lo.data(), sl.b_hi.data(), sl.a_lo.data(), sl.a_hi.data(), sl.x0.data(),
                sl.fdx.data(), sl.fe.data(), sl.fd0.data(), sl.dz2.data());
    for (int c = c_lo; c <= c_hi; ++c) {
      const int a_lo = sl.a_lo[c];
      if (a_lo > sl.a_hi[c]) continue;
      const int chunks = (sl.a_hi[c] - a_lo) / kLanes + 1;
      const float x0 = sl.x0[c], dx = sl.fdx[c], fe = sl.fe[c], fd0 = sl.fd0[c], dz2 = sl.dz2[c];
      float* num = L.num + c * L.slice + a_lo;
      float* den = kDen ? L.den + c * L.slice + a_lo : nullptr;
      for (int b = sl.b_lo[c]; b <= sl.b_hi[c]; ++b) {
        const float dy = fd0 + float(b) * fe;
        add_row<K, kDen>(num + b * L.row, kDen ? den + b * L.row : nullptr, chunks, x0, dx,
                         dy * dy + dz2, qw, ww);
      }
    }
  }
}

// Adds to n vertices out[a] of a fine row the trilinear interpolant of the coarse lattice from
// its cell corner s (row and slice strides given): column cell A[a] at fraction fa[a], the row's
// fraction fb and the slice's fc. Float, one flat loop, so that it vectorises.
SPHSTREAM_INLINE void upsample_row(float* __restrict out, const float* __restrict s,
                                   std::size_t row, std::size_t slice, const int* __restrict A,
                                   const float* __restrict fa, float fb, float fc, int n) {
  for (int a = 0; a < n; ++a) {
    const float* p = s + A[a];
    const float f = fa[a];
    auto bil = [&](const float* q) {
      const float lo = q[0] + f * (q[1] - q[0]);
      const float hi = q[row] + f * (q[row + 1] - q[row]);
      return lo + fb * (hi - lo);
    };
    const float near = bil(p), far = bil(p + slice);
    out[a] += near + fc * (far - near);
  }
}

// Adds the trilinear interpolant of the level-P lattice `coarse` (brick-aligned, isotropic step
// 2^P) to every vertex of lattice L from slice L.c_first on.
SPHSTREAM_VECTOR_CLONES void upsample(const Lattice& coarse, const Lattice& L, bool den) {
  const int ratio = coarse.st / L.st, ratio_z = coarse.depth_step / L.depth_step;
  std::array<int, BrickGrid::kTile + 1> A{};
  std::array<float, BrickGrid::kTile + 1> fa{};
  for (int a = 0; a <= L.cells; ++a) {
    double t;
    lattice_coordinate(a, 0, ratio, coarse.cells, A[a], t);
    fa[a] = float(t);
  }
  for (int c = L.c_first; c <= L.depth_cells; ++c) {
    int C;
    double fc;
    lattice_coordinate(c, 0, ratio_z, coarse.depth_cells, C, fc);
    for (int b = 0; b <= L.cells; ++b) {
      const std::size_t from = C * coarse.slice + A[b] * coarse.row, to = c * L.slice + b * L.row;
      upsample_row(L.num + to, coarse.num + from, coarse.row, coarse.slice, A.data(), fa.data(),
                   fa[b], float(fc), L.cells + 1);
      if (den)
        upsample_row(L.den + to, coarse.den + from, coarse.row, coarse.slice, A.data(), fa.data(),
                     fa[b], float(fc), L.cells + 1);
    }
  }
}

// The brick's lattice L (level `level`): its own particles exactly, then those of each particle
// level P > level on the brick's level-P lattice lod[P].
template <class K, bool kDen>
SPHSTREAM_VECTOR_CLONES void resample_lattices(const SlabGeometry& sg, const BrickParticles& p,
                                               const BrickGrid& bg,
                                               const std::vector<std::uint32_t>& active, int level,
                                               const Lattice& L,
                                               const std::array<Lattice, kLevels>& lod,
                                               std::uint32_t used) {
  const std::uint32_t *first = active.data(), *last = first + active.size();
  scatter<K, kDen>(sg, p, bg, first, last, L, [&](int P) { return P <= level; });
  for (int P = level + 1; P < kLevels; ++P)
    if (used & (1u << P))
      scatter<K, kDen>(sg, p, bg, first, last, lod[P], [&](int Q) { return Q == P; });
}

}  // namespace

BrickParticles::BrickParticles(const ViewParticles& vp, const std::vector<double>& h_eff,
                               const PerspectiveGrid& grid, KernelType k, bool den)
    : x(vp.x),
      y(vp.y),
      z(vp.z),
      support(vp.size()),
      k_lo(vp.size()),
      k_hi(vp.size()),
      inv_h(vp.size()),
      qw(vp.size()),
      ww(vp.size()),
      kernel(k),
      denominator(den) {
  const double norm = k == KernelType::CubicSplineM4 ? M4::kNorm : Wendland2::kNorm;
  tbb::parallel_for(std::size_t(0), vp.size(), [&](std::size_t n) {
    const double h = h_eff[n], ih3 = 1.0 / (h * h * h);
    support[n] = kKernelSupport * h;
    const double lo = vp.z[n] - support[n], hi = vp.z[n] + support[n];
    k_lo[n] = lo > grid.z_near() ? grid.slice_of_depth(lo) : -1e300;
    k_hi[n] = grid.slice_of_depth(std::max(hi, grid.z_near()));
    inv_h[n] = float(1.0 / h);
    qw[n] = float(vp.q[n] * ih3 * norm);
    ww[n] = den ? float(vp.w[n] * ih3 * norm) : 0.0f;
  });
}

CpuSlab::CpuSlab(const BrickGrid& bg, const BrickParticles& particles)
    : bg_(bg),
      p_(particles),
      bricks_(bg.tile_count()),
      order_begin_(bg.tile_count() + 1, 0),
      cursor_(bg.tile_count()),
      active_(bg.tile_count()) {
  for (int t = 0; t < bg.tile_count(); ++t)
    order_begin_[t + 1] = order_begin_[t] + std::size_t(bg.end(t) - bg.begin(t));
  order_.resize(order_begin_.back());
  // The largest slab's lattices, allocated once (growing slab by slab copied them each time).
  std::size_t most = 0;
  for (int sl = 0; sl < bg.slabs(); ++sl) {
    const std::int8_t* lv = bg.slab_levels(sl);
    std::size_t total = 0;
    for (int t = 0; t < bg.tile_count(); ++t)
      if (lv[t] != BrickGrid::kEmpty) total += brick_floats(lv[t]);
    most = std::max(most, total);
  }
  storage_.reserve(most);
  // A counting sort of each list by first slab keeps the list order within a slab.
  tbb::parallel_for(0, bg.tile_count(), [&](int t) {
    cursor_[t] = order_begin_[t];
    auto first_slab = [&](std::uint32_t n) { return std::clamp(bg.slab_lo(n), 0, bg.slabs()); };
    std::vector<std::size_t> next(bg.slabs() + 2, 0);  // per first slab, where its next goes
    for (const std::uint32_t* it = bg.begin(t); it != bg.end(t); ++it) ++next[first_slab(*it) + 1];
    next[0] = order_begin_[t];
    for (std::size_t k = 1; k < next.size(); ++k) next[k] += next[k - 1];
    for (const std::uint32_t* it = bg.begin(t); it != bg.end(t); ++it)
      order_[next[first_slab(*it)]++] = *it;
  });
}

void CpuSlab::update_active(int t) {
  std::vector<std::uint32_t>& active = active_[t];
  std::erase_if(active, [&](std::uint32_t n) { return bg_.slab_hi(n) < s_; });
  const std::size_t end = order_begin_[t + 1];
  for (std::size_t& c = cursor_[t]; c < end && bg_.slab_lo(order_[c]) <= s_; ++c)
    if (bg_.slab_hi(order_[c]) >= s_) active.push_back(order_[c]);
}

std::size_t CpuSlab::row_stride(int level) const { return bg_.lattice_cells(level) + kLanes; }

std::size_t CpuSlab::brick_floats(int level) const {
  return std::size_t(p_.denominator ? 2 : 1) * row_stride(level) * (bg_.lattice_cells(level) + 1) *
         (bg_.depth_cells(level) + 1);
}

CpuSlab::View CpuSlab::brick(int tx, int ty) const {
  const Brick& b = bricks_[ty * bg_.tiles_x() + tx];
  View v;
  v.level = b.level;
  if (b.level == BrickGrid::kEmpty) return v;
  v.cells = bg_.lattice_cells(b.level);
  v.depth_cells = bg_.depth_cells(b.level);
  v.depth_step = bg_.depth_step(b.level);
  v.row = row_stride(b.level);
  v.slice = v.row * (v.cells + 1);
  v.num = storage_.data() + b.offset;
  v.den = p_.denominator ? v.num + v.slice * (v.depth_cells + 1) : nullptr;
  return v;
}

void CpuSlab::build(int s) {
  s_ = s;
  k0_ = s * bg_.slab_slices();
  const std::int8_t* lv = bg_.slab_levels(s);
  nonempty_.clear();
  std::size_t total = 0;
  for (int t = 0; t < bg_.tile_count(); ++t) {
    bricks_[t].level = lv[t];
    if (lv[t] == BrickGrid::kEmpty) continue;
    nonempty_.push_back(t);
    bricks_[t].offset = total;
    total += brick_floats(lv[t]);
  }
  storage_.resize(total);
  z_.resize(bg_.slab_slices() + 1);
  for (int c = 0; c <= bg_.slab_slices(); ++c) z_[c] = bg_.grid().slice_depth(k0_ + c);

  tbb::parallel_for(0, bg_.tile_count(), [&](int t) { update_active(t); });
  tbb::parallel_for(std::size_t(0), nonempty_.size(),
                    [&](std::size_t n) { resample_brick(nonempty_[n]); });
  if (s > 0)
    tbb::parallel_for(std::size_t(0), nonempty_.size(),
                      [&](std::size_t n) { take_near_face(nonempty_[n]); });
  for (int level = BrickGrid::kMaxLevel - 1; level >= 0; --level)
    tbb::parallel_for(std::size_t(0), nonempty_.size(), [&](std::size_t n) {
      if (bricks_[nonempty_[n]].level == level) stitch_brick(nonempty_[n]);
    });
  keep_far_face();
}

void CpuSlab::resample_brick(int t) {
  static tbb::enumerable_thread_specific<std::vector<float>> lod_storage;
  const int tx = t % bg_.tiles_x(), ty = t / bg_.tiles_x(), level = bricks_[t].level;
  const int cells = bg_.lattice_cells(level), depth_cells = bg_.depth_cells(level);
  const std::size_t row = row_stride(level), slice = row * (cells + 1);
  const std::size_t count = slice * (depth_cells + 1);
  float* num = storage_.data() + bricks_[t].offset;
  std::fill_n(num, count * (p_.denominator ? 2 : 1), 0.0f);
  // Slice 0 is the near face, which the previous slab's far face overwrites.
  const Lattice L{kTile * tx,
                  kTile * ty,
                  1 << level,
                  cells,
                  depth_cells,
                  bg_.depth_step(level),
                  s_ > 0 ? 1 : 0,
                  row,
                  slice,
                  num,
                  p_.denominator ? num + count : nullptr};
  // The particle levels above the brick's that its list holds, each with a level-P lattice
  // (isotropic, every 2^P-th slice from slice 0 on).
  std::uint32_t used = 0;
  for (const std::uint32_t n : active_[t])
    if (bg_.particle_level(n) > level) used |= 1u << bg_.particle_level(n);
  std::array<Lattice, kLevels> lod{};
  std::vector<float>& buffer = lod_storage.local();
  auto lod_size = [&](int P) {
    return row_stride(P) * (bg_.lattice_cells(P) + 1) * ((bg_.slab_slices() >> P) + 1);
  };
  std::size_t need = 0;
  for (int P = level + 1; P < kLevels; ++P)
    if (used & (1u << P)) need += 2 * lod_size(P);
  buffer.assign(need, 0.0f);
  need = 0;
  for (int P = level + 1; P < kLevels; ++P)
    if (used & (1u << P)) {
      const std::size_t n = lod_size(P), r = row_stride(P);
      lod[P] = {kTile * tx,
                kTile * ty,
                1 << P,
                bg_.lattice_cells(P),
                bg_.slab_slices() >> P,
                1 << P,
                0,
                r,
                r * (bg_.lattice_cells(P) + 1),
                buffer.data() + need,
                buffer.data() + need + n};
      need += 2 * n;
    }
  const SlabGeometry sg{bg_.grid(), k0_, z_.data()};
  const bool den = p_.denominator;
  if (p_.kernel == KernelType::CubicSplineM4)
    den ? resample_lattices<M4, true>(sg, p_, bg_, active_[t], level, L, lod, used)
        : resample_lattices<M4, false>(sg, p_, bg_, active_[t], level, L, lod, used);
  else
    den ? resample_lattices<Wendland2, true>(sg, p_, bg_, active_[t], level, L, lod, used)
        : resample_lattices<Wendland2, false>(sg, p_, bg_, active_[t], level, L, lod, used);
  for (int P = level + 1; P < kLevels; ++P)
    if (used & (1u << P)) upsample(lod[P], L, den);
}

void CpuSlab::take_near_face(int t) {
  const int tx = t % bg_.tiles_x(), ty = t / bg_.tiles_x();
  const View v = brick(tx, ty);
  const int st = 1 << v.level, pc = bg_.padded_columns();
  float* num = storage_.data() + bricks_[t].offset;
  float* den = v.den ? num + (v.den - v.num) : nullptr;
  for (int b = 0; b <= v.cells; ++b)
    for (int a = 0; a <= v.cells; ++a) {
      const int i = kTile * tx + a * st, j = kTile * ty + b * st;
      // The face holds what its owner brick wrote (keep_far_face); where that brick was empty
      // the field is 0 (the face is not cleared between slabs).
      const bool written = face_levels_[tile_of_index(j, bg_.tiles_y()) * bg_.tiles_x() +
                                        tile_of_index(i, bg_.tiles_x())] != BrickGrid::kEmpty;
      const std::size_t f = std::size_t(j) * pc + i;
      num[b * v.row + a] = written ? face_num_[f] : 0.0f;
      if (den) den[b * v.row + a] = written ? face_den_[f] : 0.0f;
    }
}

const CpuSlab::Brick* CpuSlab::coarsest_containing(int i, int j) const {
  const int t = bg_.coarsest_tile_containing(s_, i, j);
  return t < 0 ? nullptr : &bricks_[t];
}

void CpuSlab::stitch_brick(int t) {
  const int tx = t % bg_.tiles_x(), ty = t / bg_.tiles_x();
  const View v = brick(tx, ty);
  const int st = 1 << v.level;
  float* num = storage_.data() + bricks_[t].offset;
  float* den = v.den ? num + (v.den - v.num) : nullptr;
  for (int b = 0; b <= v.cells; ++b)
    for (int a = 0; a <= v.cells; ++a) {
      if (a != 0 && a != v.cells && b != 0 && b != v.cells) continue;
      const int i = kTile * tx + a * st, j = kTile * ty + b * st;
      const Brick* coarse = coarsest_containing(i, j);
      if (!coarse || coarse->level <= v.level) continue;
      const int ct = int(coarse - bricks_.data());
      for (int c = 0; c <= v.depth_cells; ++c) {
        float n, d;
        interpolate(*coarse, ct % bg_.tiles_x(), ct / bg_.tiles_x(), i, j, k0_ + c * v.depth_step,
                    n, d);
        num[c * v.slice + b * v.row + a] = n;
        if (den) den[c * v.slice + b * v.row + a] = d;
      }
    }
}

void CpuSlab::interpolate(const Brick& b, int tx, int ty, double i, double j, double k, float& num,
                          float& den) const {
  const View v = brick(tx, ty);
  int a, bb, c;
  double fa, fb, fc;
  lattice_coordinate(i, kTile * tx, 1 << b.level, v.cells, a, fa);
  lattice_coordinate(j, kTile * ty, 1 << b.level, v.cells, bb, fb);
  lattice_coordinate(k, k0_, v.depth_step, v.depth_cells, c, fc);
  double n = 0.0, d = 0.0;
  for (int corner = 0; corner < 8; ++corner) {
    const int da = corner & 1, db = (corner >> 1) & 1, dc = corner >> 2;
    const double w = (da ? fa : 1.0 - fa) * (db ? fb : 1.0 - fb) * (dc ? fc : 1.0 - fc);
    if (w == 0.0) continue;
    const std::size_t at = (c + dc) * v.slice + (bb + db) * v.row + a + da;
    n += w * v.num[at];
    if (v.den) d += w * v.den[at];
  }
  num = float(n);
  den = float(d);
}

void CpuSlab::sums_at(double i, double j, double k, float& num, float& den) const {
  const int tx = tile_of_index(i, bg_.tiles_x()), ty = tile_of_index(j, bg_.tiles_y());
  const Brick& b = bricks_[ty * bg_.tiles_x() + tx];
  num = den = 0.0f;
  if (b.level != BrickGrid::kEmpty) interpolate(b, tx, ty, i, j, k, num, den);
}

void CpuSlab::keep_far_face() {
  const int pc = bg_.padded_columns(), pr = bg_.padded_rows();
  // Only the non-empty bricks' vertices are written; take_near_face reads the others as 0 from
  // face_levels_ (clearing 2 × 1 MB per slab at 640x360 was a tenth of a small frame).
  face_num_.resize(std::size_t(pc) * pr);
  face_den_.resize(p_.denominator ? face_num_.size() : 0);
  face_levels_.resize(bricks_.size());
  for (std::size_t t = 0; t < bricks_.size(); ++t) face_levels_[t] = std::int8_t(bricks_[t].level);
  // Each padded vertex belongs to the brick tile_of_index names: columns [16tx, 16tx + 16) and
  // the grid's last column to the last tile.
  tbb::parallel_for(std::size_t(0), nonempty_.size(), [&](std::size_t n) {
    const int t = nonempty_[n], tx = t % bg_.tiles_x(), ty = t / bg_.tiles_x();
    const View v = brick(tx, ty);
    const int st = 1 << v.level;
    const int i1 = tx + 1 == bg_.tiles_x() ? kTile : kTile - 1;
    const int j1 = ty + 1 == bg_.tiles_y() ? kTile : kTile - 1;
    const std::size_t far = std::size_t(v.depth_cells) * v.slice;
    for (int y = 0; y <= j1; ++y) {
      const int b = std::min(y / st, v.cells - 1);
      const float fb = float(y - b * st) / float(st);
      for (int x = 0; x <= i1; ++x) {
        const int a = std::min(x / st, v.cells - 1);
        const float fa = float(x - a * st) / float(st);
        auto bil = [&](const float* f) {
          const float* s = f + far + b * v.row + a;
          const float lo = s[0] + fa * (s[1] - s[0]);
          const float hi = s[v.row] + fa * (s[v.row + 1] - s[v.row]);
          return lo + fb * (hi - lo);
        };
        const std::size_t at = std::size_t(kTile * ty + y) * pc + kTile * tx + x;
        face_num_[at] = bil(v.num);
        if (v.den) face_den_[at] = bil(v.den);
      }
    }
  });
}

}  // namespace sphstream::runtime::cpu
