// Column mode on the CPU (cpu_column.h).
#include "runtime/cpu/cpu_column.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <vector>

#include "runtime/core/column_lod_error.h"
#include "runtime/core/column_splats.h"
#include "runtime/core/line_integral.h"
#include "runtime/core/stage_timer.h"
#include "runtime/cpu/column_kernel.h"
#include "runtime/core/simd.h"

namespace sphstream::runtime::cpu {
namespace {

// What the float tables take from a kernel's line integrals, made once per kernel (as
// LineIntegralTable::get makes the tables): f(b_i) with f(2) = 0 once more, so that full_at(2)
// reads no further, and the octave polynomials. Keyed by the table's address: get's tables
// live as long as the program.
struct KernelFloats {
  std::vector<float> full_padded;
  OctaveFit fit;
  explicit KernelFloats(const LineIntegralTable& t) : full_padded(t.full_samples()), fit(t) {
    full_padded.push_back(0.0f);
  }
  static const KernelFloats& get(const LineIntegralTable& t) {
    static std::mutex mutex;
    static std::map<const LineIntegralTable*, std::unique_ptr<const KernelFloats>> made;
    const std::lock_guard lock(mutex);
    auto& k = made[&t];
    if (!k) k = std::make_unique<const KernelFloats>(t);
    return *k;
  }
};

// The line-integral tables as the GL renderer samples them: f(b) and g(b, u) in float,
// interpolated linearly (splat_column.frag's full_integral and the bilinear texture fetch of
// partial_integral).
struct Tables {
  const float* full;
  float full_scale;  // 0.5 (n − 1)
  OctaveFit fit;     // f against b², for the unclipped splats (column_kernel.h); a copy, in reach
  const float* partial;
  int cols;
  float u_scale, b_scale;  // 0.25 (cols − 1), 0.5 (rows − 1)

  // The partial table only where a support is clipped (line_integral.h builds it on first use).
  Tables(const LineIntegralTable& t, bool clipped)
      : full(KernelFloats::get(t).full_padded.data()),
        full_scale(0.5f * float(LineIntegralTable::kFullSize - 1)),
        fit(KernelFloats::get(t).fit),
        partial(clipped ? t.partial_samples().data() : nullptr),
        cols(LineIntegralTable::kPartialCols),
        u_scale(0.25f * float(LineIntegralTable::kPartialCols - 1)),
        b_scale(0.5f * float(LineIntegralTable::kPartialRows - 1)) {}
  // f(b) for 0 <= b <= 2.
  float full_at(float b) const {
    const float x = b * full_scale;
    const int i = int(x);
    const float a = full[i];
    return a + (x - float(i)) * (full[i + 1] - a);
  }
  // g(b, u) for 0 <= b < 2: 0 below u = −2, f(b) above u = 2.
  float partial_at(float b, float u) const {
    if (u <= -2.0f) return 0.0f;
    if (u >= 2.0f) return full_at(b);
    const float x = (u + 2.0f) * u_scale, y = b * b_scale;
    const int i = std::min(int(x), cols - 2), j = int(y);
    const float fx = x - float(i), fy = y - float(j);
    const float* r0 = partial + std::size_t(j) * cols + i;
    const float* r1 = r0 + cols;
    const float top = r0[0] + fx * (r0[1] - r0[0]), bottom = r1[0] + fx * (r1[1] - r1[0]);
    return top + fy * (bottom - top);
  }
};

// One level's image, its margins included (level_size), and the ray slopes through its pixel
// centres: level pixel (I, J) is seen along (u_I, v_J, 1), u_I = (2 (I − m + 1/2) 2^L / W − 1)
// tan_x, v_J = (1 − 2 (J − m + 1/2) 2^L / H) tan_y, m its margin (Camera::pixel_ray at base pixel
// (I − m + 1/2) 2^L − 1/2).
struct Level {
  int w = 0, h = 0, tiles_x = 0, tiles_y = 0;
  std::vector<float> u, v, pixels;
  // The splats of tile t: per bucket of the level (unclipped, then clipped), those of earlier
  // tiles reaching into t (bin_level lists them, [extra_begin[2t + c], extra_begin[2t + c + 1])
  // of extra_items), then t's own range of the bucket (ColumnSplats::order_begin): all in splat
  // order, as a list of every splat touching t would hold them.
  std::vector<std::uint64_t> extra_begin;
  UninitializedVector<std::uint32_t> extra_items;  // filled by bin_level, each once
  std::size_t own_begin(const ColumnSplats& s, int level, int c, int t) const {
    return s.order_begin[s.order_first[2 * level + c] + std::size_t(t)];
  }
};

// Level pixels whose centres lie in the box [a, b) (the pixels a GL rasteriser covers).
std::array<int, 2> centre_range(float a, float b, int n) {
  return {std::max(int(std::ceil(a - 0.5f)), 0), std::min(int(std::ceil(b - 0.5f)) - 1, n - 1)};
}

// The segment of the ray s·d̂ (arc length s) inside [near, far] and, for a periodic box, inside
// the box: splat_column.frag's CLIPPED path. False when it is empty.
struct Segment {
  float z_near, z_far;
  const ClipBox* box;
  std::array<float, 3> origin;  // −box origin in box coordinates
  std::array<std::array<float, 3>, 3> axes;
  bool clip(float dx, float dy, float dz, float len, float& lo, float& hi) const {
    lo = z_near * len;
    hi = z_far * len;
    if (!box) return true;
    const float inv = 1.0f / len, size = float(box->size);
    for (int a = 0; a < 3; ++a) {
      const float e = (dx * axes[a][0] + dy * axes[a][1] + dz * axes[a][2]) * inv;
      const float o = origin[a];
      if (e == 0.0f) {
        if (o < 0.0f || o > size) return false;
        continue;
      }
      const float ta = -o / e, tb = (size - o) / e;
      lo = std::max(lo, std::min(ta, tb));
      hi = std::min(hi, std::max(ta, tb));
    }
    return hi > lo;
  }
};

// The inner loops run over whole chunks of kLanes pixels: a row of a box is rounded up to
// whole chunks (the extra pixels lie outside the particle's box, where b >= 2 adds 0, or in the
// tile's padding columns), so the compiler emits vector code without remainder loops, which for
// boxes a dozen pixels wide would cost as much as the vector part.
constexpr int kLanes = 8;
constexpr int kAccStride = kColumnTile + kLanes;  // a tile row and its padding

// R/h of the ray x = σ (u, v, 1) from the particle (px, py, pz), its closest approach at
// σ = p·d / |d|²; vv1 = v² + 1 and pyz = py v + pz are the row's.
SPHSTREAM_INLINE float ray_distance(float u, float v, float vv1, float pyz, float px, float py,
                                    float pz, float inv_h2) {
  const float sigma = (px * u + pyz) / (u * u + vv1);
  const float ox = px - sigma * u, oy = py - sigma * v, oz = pz - sigma;
  return std::sqrt((ox * ox + oy * oy + oz * oz) * inv_h2);
}

// b[m] = ray_distance of pixel m of the row, for m < chunks·kLanes.
SPHSTREAM_INLINE void row_distances(const float* __restrict u_row, int chunks, float v, float px,
                                    float py, float pz, float inv_h2, float* __restrict b) {
  const float vv1 = v * v + 1.0f, pyz = py * v + pz;
  for (int c = 0; c < chunks; ++c)
    for (int m = c * kLanes; m < (c + 1) * kLanes; ++m)
      b[m] = ray_distance(u_row[m], v, vv1, pyz, px, py, pz, inv_h2);
}

// Adds weight · f(b) to row[m], m < chunks·kLanes, for a support wholly inside [near, far]. The
// ray x = σ d, d = (u, v, 1), passes the particle p at b² = |p × d|² / (|d|² h²): the cross
// product's components are linear in u and v (one of them constant along the row) and 1/|d|² is
// the tile's (inv_d2), so a pixel costs a few multiply-adds and no division or square root. The
// products lose what σ = p·d/|d|², o = p − σ d lose (float rounding of |p| against b h). f comes
// from the octave polynomials (column_kernel.h), 0 for b² >= 4 and NaN; 8 lanes at a time.
SPHSTREAM_INLINE void add_row(const float* __restrict u_row, const float* __restrict inv_d2,
                              int chunks, float v, float px, float py, float pz, float inv_h2,
                              float weight, const OctaveFit& fit, float* __restrict row) {
  const float c1 = py - pz * v, c1c1 = c1 * c1, pxv = px * v;
  for (int c = 0; c < chunks; ++c) {
    const int m = c * kLanes;
    const v8f u = load8(u_row + m), c2 = pz * u - px, c3 = pxv - py * u;
    const v8f b2 = (c1c1 + c2 * c2 + c3 * c3) * (load8(inv_d2 + m) * inv_h2);
    store8(row + m, load8(row + m) + weight * fit.eval(b2));
  }
}

// Adds the splats listed in tile t of `lv` into acc (kColumnTile rows of kAccStride floats).
SPHSTREAM_VECTOR_CLONES
void splat_tile(const ColumnSplats& s, const Level& lv, int level, int t, const Tables& tables,
                const Segment& segment, float* acc) {
  const std::size_t clipped_from = s.bucket_begin[2 * level + 1];
  const int tx = t % lv.tiles_x, ty = t / lv.tiles_x;
  const int ti0 = tx * kColumnTile, tj0 = ty * kColumnTile;
  const int ti1 = std::min(ti0 + kColumnTile, lv.w) - 1,
            tj1 = std::min(tj0 + kColumnTile, lv.h) - 1;
  // 1/|d|² of the tile's rays, laid out as acc (the padding columns from the padded lv.u).
  std::array<float, kColumnTile * kAccStride> inv_d2;
  const int columns = std::min(kAccStride, lv.w + kLanes - ti0);
  for (int j = tj0; j <= tj1; ++j) {
    const float vv1 = lv.v[j] * lv.v[j] + 1.0f;
    float* out = &inv_d2[std::size_t(j - tj0) * kAccStride];
    for (int i = 0; i < columns; ++i) out[i] = 1.0f / (lv.u[ti0 + i] * lv.u[ti0 + i] + vv1);
  }
  auto splat = [&](std::size_t k) SPHSTREAM_INLINE_LAMBDA {
    const float* ph = &s.pos_h[4 * std::size_t(k)];
    const float* box = &s.box[4 * std::size_t(k)];
    const float px = ph[0], py = ph[1], pz = ph[2], inv_h = 1.0f / ph[3];
    const float inv_h2 = inv_h * inv_h, weight = s.q[k] * inv_h2;
    const auto [i0, i1] = centre_range(box[0], box[2], lv.w);
    const auto [j0, j1] = centre_range(box[1], box[3], lv.h);
    const int ia = std::max(i0, ti0), ib = std::min(i1, ti1);
    const int ja = std::max(j0, tj0), jb = std::min(j1, tj1);
    if (ib < ia) return;
    const int chunks = (ib - ia + kLanes) / kLanes;
    const float* u_row = lv.u.data() + ia;
    if (k < clipped_from) {
      for (int j = ja; j <= jb; ++j) {
        const std::size_t at = std::size_t(j - tj0) * kAccStride + (ia - ti0);
        add_row(u_row, inv_d2.data() + at, chunks, lv.v[j], px, py, pz, inv_h2, weight, tables.fit,
                acc + at);
      }
      return;
    }
    // A support reaching outside [near, far] or the periodic box: the partial integrals over
    // the ray's segment inside (splat_column.frag's CLIPPED path).
    const int n = ib - ia + 1;
    float b[kColumnTile + kLanes];
    for (int j = ja; j <= jb; ++j) {
      const float v = lv.v[j], vv1 = v * v + 1.0f, pyz = py * v + pz;
      float* row = acc + std::size_t(j - tj0) * kAccStride + (ia - ti0);
      row_distances(u_row, chunks, v, px, py, pz, inv_h2, b);
      for (int m = 0; m < n; ++m) {
        if (!(b[m] < 2.0f)) continue;
        const float u = u_row[m], len = std::sqrt(u * u + vv1);
        const float closest = (px * u + pyz) / len;  // arc length of the closest approach
        float lo, hi;
        if (!segment.clip(u, v, 1.0f, len, lo, hi)) continue;
        row[m] += weight * (tables.partial_at(b[m], (hi - closest) * inv_h) -
                            tables.partial_at(b[m], (lo - closest) * inv_h));
      }
    }
  };
  for (int c = 0; c < 2; ++c) {
    for (std::uint64_t it = lv.extra_begin[2 * t + c]; it != lv.extra_begin[2 * t + c + 1]; ++it)
      splat(lv.extra_items[it]);
    for (std::size_t k = lv.own_begin(s, level, c, t); k != lv.own_begin(s, level, c, t + 1); ++k)
      splat(k);
  }
}

// Lists each splat of level l in the tiles its box touches besides its own order tile (the tile
// of its box's first corner, whose range holds it), per bucket, in splat order. At R = 6 a
// quarter of the splats reach past their own tile (4·10⁶-particle Plummer sphere, 1024²);
// listing every splat in every tile it touched had cost a quarter of the splatting's time.
void bin_level(const ColumnSplats& s, int l, Level& lv) {
  const std::size_t tiles = std::size_t(lv.tiles_x) * lv.tiles_y;
  // The splats reaching past their own tile, with the tiles they touch, in splat order: found
  // in parallel over blocks of own tiles (each block's in order), then joined.
  struct Reach {
    std::uint32_t k, own;
    std::uint16_t x0, x1, y0, y1;  // tiles touched
  };
  constexpr std::size_t kBlock = 8;
  const std::size_t blocks = (tiles + kBlock - 1) / kBlock;
  std::vector<std::vector<Reach>> found(2 * blocks);  // [bucket c][block]
  tbb::parallel_for(std::size_t(0), 2 * blocks, [&](std::size_t task) {
    const int c = int(task / blocks);
    const std::size_t first = (task % blocks) * kBlock;
    std::vector<Reach>& out = found[task];
    for (std::size_t t = first; t < std::min(tiles, first + kBlock); ++t)
      for (std::size_t k = lv.own_begin(s, l, c, int(t)); k != lv.own_begin(s, l, c, int(t) + 1);
           ++k) {
        const float* box = &s.box[4 * k];
        const auto [i0, i1] = centre_range(box[0], box[2], lv.w);
        const auto [j0, j1] = centre_range(box[1], box[3], lv.h);
        if (i1 < i0 || j1 < j0) continue;
        const int x0 = i0 / kColumnTile, x1 = i1 / kColumnTile;
        const int y0 = j0 / kColumnTile, y1 = j1 / kColumnTile;
        if (x0 == x1 && y0 == y1 && std::size_t(y0) * lv.tiles_x + x0 == t) continue;
        out.push_back({std::uint32_t(k), std::uint32_t(t), std::uint16_t(x0), std::uint16_t(x1),
                       std::uint16_t(y0), std::uint16_t(y1)});
      }
  });
  // Calls f(tile u, bucket c, splat k) for every tile u but its own that splat k touches.
  auto each_extra = [&](auto&& f) {
    for (std::size_t task = 0; task < found.size(); ++task)
      for (const Reach& r : found[task])
        for (int y = r.y0; y <= r.y1; ++y)
          for (int x = r.x0; x <= r.x1; ++x) {
            const std::size_t u = std::size_t(y) * lv.tiles_x + x;
            if (u != r.own) f(u, int(task / blocks), r.k);
          }
  };
  lv.extra_begin.assign(2 * tiles + 1, 0);
  each_extra([&](std::size_t u, int c, std::uint32_t) { ++lv.extra_begin[2 * u + c + 1]; });
  for (std::size_t e = 0; e < 2 * tiles; ++e) lv.extra_begin[e + 1] += lv.extra_begin[e];
  lv.extra_items.resize(lv.extra_begin[2 * tiles]);
  std::vector<std::uint64_t> next(lv.extra_begin.begin(), lv.extra_begin.end() - 1);
  each_extra([&](std::size_t u, int c, std::uint32_t k) { lv.extra_items[next[2 * u + c]++] = k; });
}

// Adds level l (src, holding the levels above it already) to level l − 1 (dst), upsampled by 2
// as column_splats.h describes: dst pixel i sits at src coordinate x = i/2 − 1/4 + o
// (o = upsample_offset(l)), so even i take the weights at t = 3/4 around floor(x) = i/2 − 1 + o
// and odd i those at t = 1/4 around (i − 1)/2 + o; rows first into a scratch image (src's rows at
// dst's width), then columns into dst, each a kUpsampleTaps-tap sum (as splat_upsample.frag,
// which takes the 2D taps). The margins keep the taps inside src; the clamp is for safety.
void add_upsampled(const Level& src, Level& dst, int l) {
  constexpr int kTaps = kUpsampleTaps, kBefore = kTaps / 2 - 1;
  const std::array<float, kTaps> weights[2] = {upsample_weights(0.75f), upsample_weights(0.25f)};
  const int offset = upsample_offset(l);
  auto first_tap = [offset](int i) { return ((i & 1) ? i >> 1 : (i >> 1) - 1) - kBefore + offset; };
  std::vector<float> rows(std::size_t(src.h) * dst.w);
  tbb::parallel_for(0, src.h, [&](int r) {
    const float* in = &src.pixels[std::size_t(r) * src.w];
    float* out = &rows[std::size_t(r) * dst.w];
    for (int i = 0; i < dst.w; ++i) {
      const std::array<float, kTaps>& w = weights[i & 1];
      const int a = first_tap(i);
      float sum = 0.0f;
      if (a >= 0 && a + kTaps <= src.w) {
        for (int k = 0; k < kTaps; ++k) sum += w[k] * in[a + k];
      } else {
        for (int k = 0; k < kTaps; ++k) sum += w[k] * in[std::clamp(a + k, 0, src.w - 1)];
      }
      out[i] = sum;
    }
  });
  tbb::parallel_for(0, dst.h, [&](int j) {
    const std::array<float, kTaps>& w = weights[j & 1];
    const int a = first_tap(j);
    const float* in[kTaps];
    for (int k = 0; k < kTaps; ++k)
      in[k] = &rows[std::size_t(std::clamp(a + k, 0, src.h - 1)) * dst.w];
    float* __restrict out = &dst.pixels[std::size_t(j) * dst.w];
    for (int i = 0; i < dst.w; ++i) {
      float sum = 0.0f;
      for (int k = 0; k < kTaps; ++k) sum += w[k] * in[k][i];
      out[i] += sum;
    }
  });
}

// Level l of the camera's image, with its rays' slopes and no pixels yet.
Level make_level(const Camera& cam, const ViewTransform& view, int l) {
  const double ty = view.tan_half_fov_y(), tx = ty * view.aspect();
  Level L;
  L.w = level_size(cam.width, l);
  L.h = level_size(cam.height, l);
  L.tiles_x = (L.w + kColumnTile - 1) / kColumnTile;
  L.tiles_y = (L.h + kColumnTile - 1) / kColumnTile;
  const double scale = double(1 << l), m = level_margin(l);
  L.u.resize(L.w + kLanes);  // the columns right of the level for the padded chunks
  L.v.resize(L.h);
  for (int i = 0; i < L.w + kLanes; ++i)
    L.u[i] = float((2.0 * (i - m + 0.5) * scale / cam.width - 1.0) * tx);
  for (int j = 0; j < L.h; ++j)
    L.v[j] = float((1.0 - 2.0 * (j - m + 0.5) * scale / cam.height) * ty);
  return L;
}

// Adds the splats of one part of the frame to the levels' pixels: bins them, then splats every
// (level, tile) with any as one task; tiles own their pixels, so no two tasks write one float.
// A tile's pixels are read into its accumulator and written back, so the parts add up in order.
void splat_part(const ColumnSplats& splats, const Tables& tables, const Segment& segment,
                std::vector<Level>& lv, RenderStats& stats) {
  auto t0 = Clock::now();
  const int levels = splats.levels();
  tbb::parallel_for(0, levels, [&](int l) { bin_level(splats, l, lv[l]); });
  stats.stage_seconds["bin"] += seconds_since(t0);

  t0 = Clock::now();
  std::vector<std::pair<int, int>> tasks;
  for (int l = 0; l < levels; ++l)
    for (int t = 0; t < lv[l].tiles_x * lv[l].tiles_y; ++t)
      if (lv[l].extra_begin[2 * t + 2] > lv[l].extra_begin[2 * t] ||
          lv[l].own_begin(splats, l, 0, t + 1) > lv[l].own_begin(splats, l, 0, t) ||
          lv[l].own_begin(splats, l, 1, t + 1) > lv[l].own_begin(splats, l, 1, t))
        tasks.emplace_back(l, t);
  tbb::parallel_for(
      std::size_t(0), tasks.size(),
      [&](std::size_t n) {
        const auto [l, t] = tasks[n];
        Level& L = lv[l];
        const int i0 = (t % L.tiles_x) * kColumnTile, j0 = (t / L.tiles_x) * kColumnTile;
        const int w = std::min(kColumnTile, L.w - i0), j1 = std::min(j0 + kColumnTile, L.h);
        std::array<float, kColumnTile * kAccStride> acc{};
        for (int j = j0; j < j1; ++j)
          std::copy_n(&L.pixels[std::size_t(j) * L.w + i0], w,
                      &acc[std::size_t(j - j0) * kAccStride]);
        splat_tile(splats, L, l, t, tables, segment, acc.data());
        for (int j = j0; j < j1; ++j)
          std::copy_n(&acc[std::size_t(j - j0) * kAccStride], w,
                      &L.pixels[std::size_t(j) * L.w + i0]);
      },
      tbb::simple_partitioner());
  stats.stage_seconds["splat"] += seconds_since(t0);
}

}  // namespace

Image render_column(const Frame& frame, RenderStats& stats, std::size_t part_size) {
  const Camera& cam = frame.view.camera();
  Image image(cam.width, cam.height, 1);
  if (frame.depth.empty || frame.in_view() == 0) return image;

  const LineIntegralTable& kernel = LineIntegralTable::get(frame.settings.kernel);
  Segment segment{float(frame.depth.z_near), float(frame.depth.z_far), nullptr, {}, {}};
  const ClipBox& box = frame.clip();
  if (box.enabled) {
    segment.box = &box;
    for (int a = 0; a < 3; ++a) {
      const glm::dvec3 axis = box.axis[a];
      segment.axes[a] = {float(axis.x), float(axis.y), float(axis.z)};
      segment.origin[a] = float(-glm::dot(box.origin, axis));
    }
  }
  for (const char* stage : {"prepare", "bin", "splat"}) stats.stage_seconds[stage] = 0.0;
  std::vector<Level> lv;
  const ColumnPartTotals totals =
      prepare_column_parts(frame, part_size, stats, [&](const ColumnSplats& splats) {
        while (int(lv.size()) < splats.levels()) {
          lv.push_back(make_level(cam, frame.view, int(lv.size())));
          lv.back().pixels.assign(std::size_t(lv.back().w) * lv.back().h, 0.0f);
        }
        splat_part(splats, Tables(kernel, splats.clipped() > 0), segment, lv, stats);
      });
  if (lv.empty()) return image;
  const int levels = int(lv.size());

  const auto t0 = Clock::now();
  // From the coarsest level down, each level (with what the levels above it added) into the
  // next finer one; levels with nothing at or above them are skipped.
  for (int l = levels - 1; l >= 1; --l)
    if (totals.used_from(l)) add_upsampled(lv[l], lv[l - 1], l);
  // A column density is a sum of non-negative terms: what float rounding of the partial
  // integrals' differences leaves below 0 is 0 (as the GL renderer does).
  for (std::size_t k = 0; k < image.pixels.size(); ++k)
    image.pixels[k] = std::max(lv[0].pixels[k], 0.0f);
  stats.stage_seconds["upsample"] = seconds_since(t0);
  stats.extra["lod_error_estimate"] = column_lod_error_estimate(totals.lod_error2, frame, image);
  return image;
}

}  // namespace sphstream::runtime::cpu
