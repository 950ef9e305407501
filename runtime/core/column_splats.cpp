// Column mode's host preparation (column_splats.h).
#include "runtime/core/column_splats.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <numbers>

#include "runtime/core/column_lod_error.h"
#include "runtime/core/view_particles.h"
#include "runtime/core/world_particles.h"

namespace sphstream::runtime {

namespace {

struct Footprint {
  bool visible = false;
  bool clipped = false;  // support reaches outside [near, far] or outside the periodic box
  int level = 0;
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // base pixels, not clipped (visible: it meets the image)
  double radius = 0;                      // the box's radius in base pixels, for the level
};

// The level of a footprint of radius r pixels: L = ceil(log2(r / r_max) − 1e-12), at most
// max_level, 0 for r <= r_max; as the smallest L with r <= T_L = r_max 2^L 2^1e-12. For the
// angular radius r = asin(ρ/d)/κ the same test reads ρ/d <= sin(κ T_L) (every ratio passes once
// κ T_L >= π/2), so that a frame's particles need neither asin nor log2, only compares against
// the few thresholds made once per frame (the two libm calls were most of the footprints' time).
struct LevelRule {
  static constexpr int kMaxLevels = 31;
  double r_max = 0.0;
  int max_level = 0;
  std::array<double, kMaxLevels + 1> radius{}, sine2{};  // T_L and sin²(κ T_L)
  LevelRule(double r_max_px, int max_level_, double kappa)
      : r_max(r_max_px), max_level(std::min(max_level_, kMaxLevels)) {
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

// What footprint() takes from a frame, once per frame.
struct FootprintFrame {
  double W, H, z_near, z_far;
  double sx, sy;  // pixels per unit slope: W / (2 tan_x), H / (2 tan_y)
  const ClipBox& clip;
  FootprintFrame(const Frame& f, const ClipBox& clip_box)
      : W(f.view.camera().width),
        H(f.view.camera().height),
        z_near(f.depth.z_near),
        z_far(f.depth.z_far),
        sx(0.5 * W / (f.view.tan_half_fov_y() * f.view.aspect())),
        sy(0.5 * H / f.view.tan_half_fov_y()),
        clip(clip_box) {}
};

// Always inlined: out of line in each of prepare's two instantiations, it cost 3 % of a frame.
[[gnu::always_inline]] inline Footprint footprint(double x, double y, double z, double rho,
                                                  const FootprintFrame& f, const LevelRule& rule) {
  Footprint fp;
  const double W = f.W, H = f.H;
  if (z + rho <= f.z_near || z - rho >= f.z_far) return fp;  // outside [near, far]
  fp.clipped = z - rho < f.z_near || z + rho > f.z_far;
  // A support crossing a face of a periodic box is cut there: a sharp edge in the image, so it
  // is splatted at full resolution (a coarse level would blur the box's outline).
  const bool box_cut = f.clip.enabled && f.clip.crosses({x, y, z}, rho);
  fp.clipped = fp.clipped || box_cut;
  // The footprint's radius in pixels for the level choice: the box's, but never more than the
  // angular radius α = asin(ρ/|c|) of the support seen from the eye over the largest angle a
  // pixel subtends (κ, at the image centre). The box of a support near the eye stretches far
  // across the image while its line integrals vary over α; choosing by the box alone put such
  // particles on levels too coarse for them (6.7e-3 rel. L2 from inside a Plummer sphere at
  // 16 px, against 1e-3 from outside). The level of the smaller radius is the smaller level.
  const double rho2 = rho * rho, dist2 = x * x + y * y + z * z;
  double r_box = 0.0;
  if (z > rho * (1.0 + 1e-9)) {
    // The angular extent in each view plane (centre (a, z), a = x or y): the slopes m = a'/z' of
    // the two tangent lines through the eye, (a − m z)² = ρ² (1 + m²), are
    // (a z ∓ ρ √(a² + z² − ρ²)) / (z² − ρ²); one division for all four.
    const double denom = z * z - rho2, inv = 1.0 / denom;
    const double rx = rho * std::sqrt(std::max(0.0, x * x + denom));
    const double ry = rho * std::sqrt(std::max(0.0, y * y + denom));
    const double cx = 0.5 * W, cy = 0.5 * H, kx = f.sx * inv, ky = f.sy * inv;
    fp.x0 = cx + (x * z - rx) * kx;
    fp.x1 = cx + (x * z + rx) * kx;
    fp.y0 = cy - (y * z + ry) * ky;  // image rows grow downwards
    fp.y1 = cy - (y * z - ry) * ky;
    r_box = std::max(rx * kx, ry * ky);
  } else {
    // The support contains the eye or crosses z = 0: no bounded box, so the whole image, at the
    // level of its angular radius (all of the image's when the eye is inside): a huge particle
    // of a Plummer sphere's outskirts beside the camera would otherwise cost a partial integral
    // at every pixel of level 0.
    constexpr double kAll = 1e30;  // the level's margins too, once clipped to them
    fp.x0 = -kAll, fp.y0 = -kAll, fp.x1 = kAll, fp.y1 = kAll;
    r_box = 0.5 * std::max(W, H);
  }
  fp.radius = r_box;
  if (rule.r_max > 0.0 && !box_cut)  // without a bounded angle (eye inside), the box's alone
    fp.level = dist2 > rho2 ? std::min(rule.of_radius(r_box), rule.of_ratio(rho2, dist2))
                            : rule.of_radius(r_box);
  // Only supports meeting the image count: one outside it adds nothing to it, where upsampled
  // from a margin it would add that level's interpolation error alone.
  fp.visible =
      std::min(fp.x1, W) > std::max(fp.x0, 0.0) && std::min(fp.y1, H) > std::max(fp.y0, 0.0);
  return fp;
}

// Pixel centres c + 1/2 (level pixels) inside [a, b).
std::uint64_t centres_in(double a, double b) {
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

// The splats of the particles [first, last) of `src` (a ViewParticleArrays or WorldParticles:
// world_particles.h) into s, whose arrays are reused.
template <class Source>
void prepare(const Frame& frame, const Source& src, std::size_t first, std::size_t last,
             ColumnSplats& s) {
  const Camera& cam = frame.view.camera();
  const double kappa = frame.view.pixel_angle();
  const double min_h_cells = frame.settings.min_h_cells;
  const int max_level = max_level_for(cam);
  const LevelRule rule(frame.settings.splat_max_radius_px, max_level, kappa);
  const FootprintFrame geometry(frame, src.clip());
  std::array<double, LevelRule::kMaxLevels + 1> level_scale;  // 2^−L, exact
  for (int l = 0; l <= LevelRule::kMaxLevels; ++l) level_scale[l] = std::ldexp(1.0, -l);
  last = std::min(last, src.size());
  first = std::min(first, last);
  const std::size_t n = last - first;
  // Stable counting sort by key, in parallel: each chunk of particles places its footprints and
  // counts its keys, a prefix over (key, chunk) gives every chunk its places, and each chunk fills
  // them in its own order — a serial pass's order. The key is the bucket (2·level + clipped) and,
  // within it, the kSplatOrderTile² tile of the level holding the box's first corner: a tile's
  // splats are then neighbours in memory (the CPU splatter reads them tile by tile; in the input's
  // order, a random one for a generated sphere, a quarter of its time went to cache misses). The
  // per-particle array is compact and left uninitialised: at 10⁶ particles zeroing and faulting
  // in a wider one cost more than the footprints' arithmetic. (Keeping only the keys and making
  // the boxes again in the second pass was slower: 0.185 -> 0.216 s at 4·10⁶.)
  using Placed = ColumnSplats::Placed;
  s.placed.resize(n);
  Placed* const placed = s.placed.data();  // particle first + k at k
  const int buckets = 2 * (max_level + 1);
  std::vector<int> tiles_x(max_level + 1);
  // Per level: its margin and size in level pixels, to which its boxes are clipped.
  std::vector<double> margin(max_level + 1), size_x(max_level + 1), size_y(max_level + 1);
  std::vector<std::size_t> key_begin(buckets + 1, 0);  // bucket b's keys: [key_begin[b], ...[b+1])
  for (int b = 0; b < buckets; ++b) {
    const int l = b / 2;
    margin[l] = level_margin(l);
    size_x[l] = level_size(cam.width, l);
    size_y[l] = level_size(cam.height, l);
    tiles_x[l] = (level_size(cam.width, l) + kSplatOrderTile - 1) / kSplatOrderTile;
    const int tiles_y = (level_size(cam.height, l) + kSplatOrderTile - 1) / kSplatOrderTile;
    key_begin[b + 1] = key_begin[b] + std::size_t(tiles_x[l]) * tiles_y;
  }
  const std::size_t keys = key_begin[buckets];
  // Enough chunks for the threads to share, few enough that the [chunk][key] table stays small:
  // the cpu renderer's parts of 2^18 particles (cpu_column.h) make 64, for up to a few dozen
  // threads.
  const std::size_t chunk_size = std::max<std::size_t>(4096, (n + 255) / 256);
  const std::vector<ParticleChunk> chunk_list = chunks_in(src, chunk_size, first, last);
  const std::size_t chunks = chunk_list.size();
  std::vector<std::size_t> place(chunks * keys, 0);  // [chunk][key]
  std::vector<std::uint64_t> pairs(chunks, 0);
  const ColumnLodError lod_error(frame.settings.kernel, frame.settings.splat_max_radius_px);
  std::vector<double> lod_error2(chunks, 0.0);
  tbb::parallel_for(std::size_t(0), chunks, [&](std::size_t c) {
    const ParticleChunk& chunk = chunk_list[c];
    // The chunk's counts in locals, stored once: neighbouring chunks' pairs[c] share a cache
    // line, and other threads' chunks write them (false sharing was 14 % of this pass's time).
    std::size_t* const counts = &place[c * keys];
    std::uint64_t chunk_pairs = 0;
    double chunk_error2 = 0.0;
    ViewParticle p;
    for (std::size_t i = chunk.begin; i < chunk.end; ++i) {
      Placed& pl = placed[chunk.first - first + (i - chunk.begin)];
      pl.key = -1;
      if (!src.load(chunk, i, p)) continue;
      const double h = widened_h(p.h, p.z, kappa, min_h_cells);
      const Footprint fp = footprint(p.x, p.y, p.z, 2.0 * h, geometry, rule);
      if (!fp.visible) continue;
      const int bucket = 2 * fp.level + (fp.clipped ? 1 : 0);
      const double inv = level_scale[fp.level], m = margin[fp.level];
      const double sx = size_x[fp.level], sy = size_y[fp.level];
      const double b[4] = {std::max(fp.x0 * inv + m, 0.0), std::max(fp.y0 * inv + m, 0.0),
                           std::min(fp.x1 * inv + m, sx), std::min(fp.y1 * inv + m, sy)};
      for (int e = 0; e < 4; ++e) pl.box[e] = float(b[e]);
      const int tx = int(b[0]) / kSplatOrderTile, ty = int(b[1]) / kSplatOrderTile;
      const std::size_t key = key_begin[bucket] + std::size_t(ty) * tiles_x[fp.level] + tx;
      pl.key = std::int32_t(std::min(key, key_begin[bucket + 1] - 1));
      chunk_pairs += centres_in(b[0], b[2]) * centres_in(b[1], b[3]);
      ++counts[pl.key];
      if (fp.level > 0) {
        // column_lod_error.h: ε(s)² q²/(h² d²), s the footprint's radius in level pixels (the
        // smaller of the box's and the angular one, as the level rule takes them).
        const double dist2 = p.x * p.x + p.y * p.y + p.z * p.z;
        const double r = std::min(fp.radius, 2.0 * h / (kappa * std::sqrt(dist2)));
        chunk_error2 += lod_error.eps2(r * inv) * (p.q * p.q) / (h * h * dist2);
      }
    }
    pairs[c] = chunk_pairs;
    lod_error2[c] = chunk_error2;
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
    for (std::size_t i = chunk.begin; i < chunk.end; ++i) {
      const Placed& pl = placed[chunk.first - first + (i - chunk.begin)];
      if (pl.key < 0) continue;
      const std::size_t k = next[pl.key]++;
      const ViewParticle p = src.at(chunk, i);  // in view: placed above
      const double h = widened_h(p.h, p.z, kappa, min_h_cells);
      const float pos[4] = {float(p.x), float(p.y), float(p.z), float(h)};
      for (int e = 0; e < 4; ++e) {
        s.pos_h[4 * k + e] = pos[e];
        s.box[4 * k + e] = pl.box[e];
      }
      s.q[k] = float(p.q);
    }
  });
  s.pairs = 0;
  for (const std::uint64_t k : pairs) s.pairs += k;
  s.lod_error2 = 0.0;
  for (const double e : lod_error2) s.lod_error2 += e;
}

}  // namespace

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
    ++totals.parts;
    totals.pairs += splats.pairs;
    totals.lod_error2 += splats.lod_error2;
    if (splats.size() == 0) continue;
    totals.clipped += splats.clipped();
    if (totals.levels() < splats.levels()) totals.level_used.resize(splats.levels(), false);
    for (int l = 0; l < splats.levels(); ++l)
      totals.level_used[l] = totals.level_used[l] || splats.level_used(l);
    splat(splats);
  }
  stats.stage_seconds["prepare"] += seconds;
  stats.particle_pixel_pairs = totals.pairs;
  stats.extra["splat_levels"] = totals.levels();
  stats.extra["splats_clipped"] = totals.clipped;
  stats.extra["prepare_parts"] = totals.parts;
  return totals;
}

}  // namespace sphstream::runtime
