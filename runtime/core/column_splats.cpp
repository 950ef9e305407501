// Column mode's host preparation (column_splats.h).
#include "runtime/core/column_splats.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <numbers>

#include "runtime/core/column_lod_error.h"
#include "runtime/core/simd.h"
#include "runtime/core/view_particles.h"
#include "runtime/core/world_particles.h"

namespace sphstream::runtime {

namespace {

// The level of a footprint of radius r pixels: L = ceil(log2(r / r_max) − 1e-12), at most
// max_level, 0 for r <= r_max; as the smallest L with r <= T_L = r_max 2^L 2^1e-12. For the
// angular radius r = asin(ρ/d)/κ the same test reads ρ/d <= sin(κ T_L) (every ratio passes once
// κ T_L >= π/2), so that a frame's particles need neither asin nor log2, only compares against
// the few thresholds made once per frame (the two libm calls were most of the footprints' time).
struct LevelRule : ColumnLevelRule {
  LevelRule(double r_max_px, int max_level_, double kappa) {
    r_max = r_max_px;
    max_level = std::min(max_level_, kMaxLevels);
    for (int l = 0; l <= max_level; ++l) {
      radius[l] = r_max * std::exp2(double(l) + 1e-12);
      const double angle = kappa * radius[l];
      sine2[l] = angle < 0.5 * std::numbers::pi ? std::sin(angle) * std::sin(angle) : 4.0;
    }
  }
  int of_radius(double r) const {
    int l = 0;
    while (l < max_level && r > radius[l]) ++l;
    return l;
  }
  // The level of ρ/d as rho2 = ρ² against dist2 = d² (ρ/d > sin ⇔ ρ² > sin² d²: no square root
  // and no division per particle).
  int of_ratio(double rho2, double dist2) const {
    int l = 0;
    while (l < max_level && rho2 > sine2[l] * dist2) ++l;
    return l;
  }
};

// Pixel centres c + 1/2 (level pixels) inside [a, b).
SPHSTREAM_INLINE std::uint64_t centres_in(double a, double b) {
  const double n = std::ceil(b - 0.5) - std::ceil(a - 0.5);
  return n > 0 ? std::uint64_t(n) : 0;
}

int max_level_for(const Camera& cam) {
  int l = 0;
  while ((1 << (l + 1)) <= std::max(cam.width, cam.height)) ++l;
  return l;
}

// src's chunks of at most max_size particles, cut to the particles [first, last) of the chunks'
// numbering (ParticleChunk::first).
template <class Source>
std::vector<ParticleChunk> chunks_in(const Source& src, std::size_t max_size, std::size_t first,
                                     std::size_t last) {
  std::vector<ParticleChunk> out;
  for (ParticleChunk c : src.chunks(max_size)) {
    const std::size_t a = std::max(first, c.first), b = std::min(last, c.first + (c.end - c.begin));
    if (a >= b) continue;
    out.push_back({c.part, c.begin + (a - c.first), c.begin + (b - c.first), a});
  }
  return out;
}

// What placing a block of particles takes from the frame, made once per preparation.
struct PlaceFrame {
  double W, H, z_near, z_far;
  double sx, sy;  // pixels per unit slope: W / (2 tan_x), H / (2 tan_y)
  double kappa, min_h_cells;
  const ClipBox& clip;
  LevelRule rule;
  ColumnLodError lod_error;
  // Per level: its scale 2^−L (exact), its margin and size in level pixels, to which its boxes
  // are clipped, and its order tiles a row; per bucket, its first key.
  std::vector<double> scale, margin, size_x, size_y;
  std::vector<int> tiles_x;
  std::vector<std::size_t> key_begin;  // bucket b's keys: [key_begin[b], key_begin[b + 1])

  PlaceFrame(const Frame& f, const ClipBox& clip_box, int max_level)
      : W(f.view.camera().width),
        H(f.view.camera().height),
        z_near(f.depth.z_near),
        z_far(f.depth.z_far),
        sx(0.5 * W / (f.view.tan_half_fov_y() * f.view.aspect())),
        sy(0.5 * H / f.view.tan_half_fov_y()),
        kappa(f.view.pixel_angle()),
        min_h_cells(f.settings.min_h_cells),
        clip(clip_box),
        rule(f.settings.splat_max_radius_px, max_level, kappa),
        lod_error(f.settings.kernel, f.settings.splat_max_radius_px) {
    const Camera& cam = f.view.camera();
    const int buckets = 2 * (max_level + 1);
    key_begin.assign(buckets + 1, 0);
    for (int l = 0; l <= max_level; ++l) {
      scale.push_back(std::ldexp(1.0, -l));
      margin.push_back(level_margin(l));
      size_x.push_back(level_size(cam.width, l));
      size_y.push_back(level_size(cam.height, l));
      tiles_x.push_back((level_size(cam.width, l) + kSplatOrderTile - 1) / kSplatOrderTile);
      const int tiles_y = (level_size(cam.height, l) + kSplatOrderTile - 1) / kSplatOrderTile;
      for (int c = 0; c < 2; ++c)
        key_begin[2 * l + c + 1] = key_begin[2 * l + c] + std::size_t(tiles_x[l]) * tiles_y;
    }
  }
};

// What a chunk's blocks add up to.
struct PlaceTotals {
  std::uint64_t pairs = 0;
  double error2 = 0.0;
};

// Places the particles of block b (its h widened here) into out[0 .. b.n): each visible one's
// box on its level, its key (the bucket, 2·level + clipped, and the order tile of the box's first
// corner) counted in counts[key], and the values its splat takes; key −1 for the others.
//
// The footprint, in double: its box, the extent of the support's tangent cone on the image, and
// its radius for the level choice: the box's, but never more than the angular radius α =
// asin(ρ/|c|) of the support seen from the eye over the largest angle a pixel subtends (κ, at the
// image centre). The box of a support near the eye stretches far across the image while its
// line integrals vary over α; choosing by the box alone put such particles on levels too coarse
// for them (6.7e-3 rel. L2 from inside a Plummer sphere at 16 px, against 1e-3 from outside).
// The level of the smaller radius is the smaller level. The footprints of the whole block are
// made first, in a loop without branches that the compiler vectorises; particle by particle
// they had cost most of a 4·10⁶-particle frame's preparation.
SPHSTREAM_VECTOR_CLONES
void place_block(ViewBlock& b, const PlaceFrame& f, ColumnSplats::Placed* __restrict out,
                 std::size_t* __restrict counts, PlaceTotals& totals) {
  const std::size_t n = b.n;
  for (std::size_t k = 0; k < n; ++k) b.h[k] = widened_h(b.h[k], b.z[k], f.kappa, f.min_h_cells);
  // A support crossing a face of a periodic box is cut there: a sharp edge in the image, so it
  // is splatted at full resolution (a coarse level would blur the box's outline).
  // 0 or 1, of the doubles' width: arrays of bool kept the loop below scalar.
  std::int64_t cut[kViewBlock];
  for (std::size_t k = 0; k < n; ++k)
    cut[k] = f.clip.enabled && f.clip.crosses({b.x[k], b.y[k], b.z[k]}, 2.0 * b.h[k]);
  double x0[kViewBlock], y0[kViewBlock], x1[kViewBlock], y1[kViewBlock], radius[kViewBlock];
  double rho2[kViewBlock], dist2[kViewBlock], error_r[kViewBlock], error_w[kViewBlock];
  std::int64_t keep[kViewBlock], clipped[kViewBlock];
  // Supports that contain the eye or cross z = 0 have no bounded box: the whole image (the
  // level's margins too, once clipped to them), at the level of their angular radius (all of
  // the image's when the eye is inside): a huge particle of a Plummer sphere's outskirts beside
  // the camera would otherwise cost a partial integral at every pixel of level 0.
  constexpr double kAll = 1e30;
  const double cx = 0.5 * f.W, cy = 0.5 * f.H, whole = 0.5 * std::max(f.W, f.H);
  for (std::size_t k = 0; k < n; ++k) {
    const double x = b.x[k], y = b.y[k], z = b.z[k], rho = 2.0 * b.h[k];
    const double r2 = rho * rho, d2 = x * x + y * y + z * z;
    // The angular extent in each view plane (centre (a, z), a = x or y): the slopes m = a'/z' of
    // the two tangent lines through the eye, (a − m z)² = ρ² (1 + m²), are
    // (a z ∓ ρ √(a² + z² − ρ²)) / (z² − ρ²); one division for all four.
    const bool bounded = z > rho * (1.0 + 1e-9);
    const double denom = z * z - r2, inv = 1.0 / (bounded ? denom : 1.0);
    const double rx = rho * std::sqrt(std::max(0.0, x * x + denom));
    const double ry = rho * std::sqrt(std::max(0.0, y * y + denom));
    const double kx = f.sx * inv, ky = f.sy * inv;
    x0[k] = bounded ? cx + (x * z - rx) * kx : -kAll;
    x1[k] = bounded ? cx + (x * z + rx) * kx : kAll;
    y0[k] = bounded ? cy - (y * z + ry) * ky : -kAll;  // image rows grow downwards
    y1[k] = bounded ? cy - (y * z - ry) * ky : kAll;
    radius[k] = bounded ? std::max(rx * kx, ry * ky) : whole;
    const bool in_depth = !(z + rho <= f.z_near) & !(z - rho >= f.z_far);
    clipped[k] = (z - rho < f.z_near) | (z + rho > f.z_far) | cut[k];
    // Only supports meeting the image count: one outside it adds nothing to it, where upsampled
    // from a margin it would add that level's interpolation error alone.
    const bool visible = (std::min(x1[k], f.W) > std::max(x0[k], 0.0)) &
                         (std::min(y1[k], f.H) > std::max(y0[k], 0.0));
    keep[k] = in_depth & visible;
    rho2[k] = r2;
    dist2[k] = d2;
    // column_lod_error.h: ε(s)² q²/(h² d²), s the footprint's radius in level pixels (the
    // smaller of the box's and the angular one, as the level rule takes them).
    error_r[k] = std::min(radius[k], rho / (f.kappa * std::sqrt(d2)));
    error_w[k] = (b.q[k] * b.q[k]) / (b.h[k] * b.h[k] * d2);
  }
  std::uint64_t pairs = 0;
  double error2 = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    ColumnSplats::Placed& pl = out[k];
    pl.key = -1;
    if (!(b.in[k] && keep[k])) continue;
    int level = 0;
    if (f.rule.r_max > 0.0 && !cut[k])  // without a bounded angle (eye inside), the box's alone
      level = dist2[k] > rho2[k]
                  ? std::min(f.rule.of_radius(radius[k]), f.rule.of_ratio(rho2[k], dist2[k]))
                  : f.rule.of_radius(radius[k]);
    const int bucket = 2 * level + (clipped[k] ? 1 : 0);
    const double inv = f.scale[level], m = f.margin[level];
    const double bx[4] = {std::max(x0[k] * inv + m, 0.0), std::max(y0[k] * inv + m, 0.0),
                          std::min(x1[k] * inv + m, f.size_x[level]),
                          std::min(y1[k] * inv + m, f.size_y[level])};
    for (int e = 0; e < 4; ++e) pl.box[e] = float(bx[e]);
    const int tx = int(bx[0]) / kSplatOrderTile, ty = int(bx[1]) / kSplatOrderTile;
    const std::size_t key = f.key_begin[bucket] + std::size_t(ty) * f.tiles_x[level] + tx;
    pl.key = std::int32_t(std::min(key, f.key_begin[bucket + 1] - 1));
    pairs += centres_in(bx[0], bx[2]) * centres_in(bx[1], bx[3]);
    ++counts[pl.key];
    pl.pos_h[0] = float(b.x[k]);
    pl.pos_h[1] = float(b.y[k]);
    pl.pos_h[2] = float(b.z[k]);
    pl.pos_h[3] = float(b.h[k]);
    pl.q = float(b.q[k]);
    if (level > 0) error2 += f.lod_error.eps2(error_r[k] * inv) * error_w[k];
  }
  totals.pairs += pairs;
  totals.error2 += error2;
}

// The splats of the particles [first, last) of `src` (a ViewParticleArrays or WorldParticles:
// world_particles.h) into s, whose arrays are reused.
template <class Source>
void prepare(const Frame& frame, const Source& src, std::size_t first, std::size_t last,
             ColumnSplats& s) {
  const int max_level = max_level_for(frame.view.camera());
  const PlaceFrame place_frame(frame, src.clip(), max_level);
  last = std::min(last, src.size());
  first = std::min(first, last);
  const std::size_t n = last - first;
  // Stable counting sort by key, in parallel: each chunk of particles places its footprints and
  // counts its keys, a prefix over (key, chunk) gives every chunk its places, and each chunk fills
  // them in its own order — a serial pass's order. The key is the bucket (2·level + clipped) and,
  // within it, the kSplatOrderTile² tile of the level holding the box's first corner: a tile's
  // splats are then neighbours in memory (the CPU splatter reads them tile by tile; in the input's
  // order, a random one for a generated sphere, a quarter of its time went to cache misses). The
  // per-particle array is left uninitialised: at 10⁶ particles zeroing and faulting in a wider
  // one cost more than the footprints' arithmetic. It holds each splat's values too, so that the
  // second pass only moves them: reading the particles again cost that pass a view transform.
  using Placed = ColumnSplats::Placed;
  s.placed.resize(n);
  Placed* const placed = s.placed.data();  // particle first + k at k
  const int buckets = 2 * (max_level + 1);
  const std::vector<std::size_t>& key_begin = place_frame.key_begin;
  const std::size_t keys = key_begin[buckets];
  // Enough chunks for the threads to share, few enough that the [chunk][key] table stays small:
  // the cpu renderer's parts of 2^18 particles (cpu_column.h) make 64, for up to a few dozen
  // threads.
  const std::size_t chunk_size = std::max<std::size_t>(4096, (n + 255) / 256);
  const std::vector<ParticleChunk> chunk_list = chunks_in(src, chunk_size, first, last);
  const std::size_t chunks = chunk_list.size();
  std::vector<std::size_t> place(chunks * keys, 0);  // [chunk][key]
  std::vector<PlaceTotals> totals(chunks);
  tbb::parallel_for(std::size_t(0), chunks, [&](std::size_t c) {
    const ParticleChunk& chunk = chunk_list[c];
    // The chunk's counts and totals in locals, stored once: neighbouring chunks' totals share a
    // cache line, and other threads' chunks write them (false sharing was 14 % of this pass's
    // time).
    PlaceTotals chunk_totals;
    ViewBlock block;
    for (std::size_t i = chunk.begin; i < chunk.end; i += kViewBlock) {
      src.load_block(chunk, i, block);
      place_block(block, place_frame, &placed[chunk.first - first + (i - chunk.begin)],
                  &place[c * keys], chunk_totals);
    }
    totals[c] = chunk_totals;
  });
  std::vector<std::size_t> count(buckets + 1, 0);
  std::size_t at = 0;
  for (int b = 0; b < buckets; ++b) {
    count[b] = at;
    for (std::size_t key = key_begin[b]; key < key_begin[b + 1]; ++key)
      for (std::size_t c = 0; c < chunks; ++c) {
        const std::size_t k = place[c * keys + key];
        place[c * keys + key] = at;
        at += k;
      }
  }
  count[buckets] = at;
  int levels = 1;
  for (int b = 0; b < buckets; ++b)
    if (count[b + 1] > count[b]) levels = b / 2 + 1;
  s.bucket_begin.assign(count.begin(), count.begin() + 2 * levels + 1);
  s.order_first.assign(key_begin.begin(), key_begin.begin() + 2 * levels + 1);
  s.order_begin.resize(key_begin[2 * levels] + 1);
  for (std::size_t key = 0; key < key_begin[2 * levels]; ++key) s.order_begin[key] = place[key];
  s.order_begin.back() = count[2 * levels];
  const std::size_t m = count[buckets];
  s.pos_h.resize(4 * m);
  s.box.resize(4 * m);
  s.q.resize(m);
  tbb::parallel_for(std::size_t(0), chunks, [&](std::size_t c) {
    const ParticleChunk& chunk = chunk_list[c];
    std::size_t* next = &place[c * keys];
    const Placed* from = &placed[chunk.first - first];
    for (std::size_t i = 0; i < chunk.end - chunk.begin; ++i) {
      const Placed& pl = from[i];
      if (pl.key < 0) continue;
      const std::size_t k = next[pl.key]++;
      for (int e = 0; e < 4; ++e) {
        s.pos_h[4 * k + e] = pl.pos_h[e];
        s.box[4 * k + e] = pl.box[e];
      }
      s.q[k] = pl.q;
    }
  });
  s.pairs = 0;
  s.lod_error2 = 0.0;
  for (const PlaceTotals& t : totals) {
    s.pairs += t.pairs;
    s.lod_error2 += t.error2;
  }
}

}  // namespace

ColumnLevelRule column_level_rule(const Frame& frame) {
  return LevelRule(frame.settings.splat_max_radius_px, max_level_for(frame.view.camera()),
                   frame.view.pixel_angle());
}

std::size_t column_particles(const Frame& frame) {
  return frame.world ? frame.world->size() : frame.particles.size();
}

void prepare_column_splats(const Frame& frame, std::size_t first, std::size_t last,
                           ColumnSplats& out) {
  if (frame.world)
    prepare(frame, *frame.world, first, last, out);
  else
    prepare(frame, ViewParticleArrays(frame.particles), first, last, out);
}

void ColumnPartTotals::add(const std::vector<std::size_t>& bucket_begin, std::uint64_t part_pairs,
                           double part_error2) {
  ++parts;
  pairs += part_pairs;
  lod_error2 += part_error2;
  const int part_levels = int(bucket_begin.size() - 1) / 2;
  if (part_levels <= 0 || bucket_begin.back() == bucket_begin.front()) return;
  if (levels() < part_levels) level_used.resize(part_levels, false);
  for (int l = 0; l < part_levels; ++l) {
    clipped += bucket_begin[2 * l + 2] - bucket_begin[2 * l + 1];
    level_used[l] = level_used[l] || bucket_begin[2 * l] != bucket_begin[2 * l + 2];
  }
}

void ColumnPartTotals::record(RenderStats& stats) const {
  stats.particle_pixel_pairs = pairs;
  stats.extra["splat_levels"] = levels();
  stats.extra["splats_clipped"] = clipped;
  stats.extra["prepare_parts"] = parts;
}

ColumnPartTotals prepare_column_parts(const Frame& frame, std::size_t part_size, RenderStats& stats,
                                      const std::function<void(const ColumnSplats&)>& splat) {
  ColumnPartTotals totals;
  ColumnSplats splats;  // one part's, its memory reused by the next
  double seconds = 0.0;
  const std::size_t n = column_particles(frame);
  part_size = std::max<std::size_t>(part_size, 1);
  for (std::size_t first = 0; first < n; first += part_size) {
    const auto t0 = std::chrono::steady_clock::now();
    prepare_column_splats(frame, first, std::min(n, first + part_size), splats);
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    totals.add(splats.bucket_begin, splats.pairs, splats.lod_error2);
    if (splats.size() > 0) splat(splats);
  }
  stats.stage_seconds["prepare"] += seconds;
  totals.record(stats);
  return totals;
}

}  // namespace sphstream::runtime
