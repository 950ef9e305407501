// Column mode's host preparation, shared by the GL (runtime/gl/column_splatter.h) and CPU
// (runtime/cpu/cpu_column.h) renderers: widened smoothing lengths, each particle's footprint box
// on the image and its level of the 2D level of detail, in double.
//
// 2D level of detail (RenderSettings::splat_max_radius_px = r_max): a particle whose footprint
// radius r (pixels of the final image) exceeds r_max is splatted into level L = ceil(log2(r/r_max))
// — an image 2^L times coarser, sampled at the rays through its own pixel centres — so it covers
// at most ~(2 r_max)² pixels there. Levels are upsampled (upsample_weights, below) and summed
// into level 0. Particles whose support
// contains the eye or crosses the z = 0 plane have no bounded footprint; they are splatted at level
// 0 over the whole image (exact), as are supports cut by a periodic box's face (a coarse level
// would blur the box's outline).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

#include "runtime/core/renderer.h"
#include "runtime/core/uninitialized.h"

namespace sphstream::runtime {

// Within a bucket, splats are ordered by the tile of this many level pixels square that holds
// their box's first corner (the CPU splatter's tile, cpu_column.h), row-major.
inline constexpr int kSplatOrderTile = 64;

struct ColumnSplats {
  // Filled in parallel, each once: not zeroed first (uninitialized.h).
  UninitializedVector<float> pos_h;  // 4 per splat: view x, y, z, h_eff
  UninitializedVector<float> box;    // 4 per splat: x0, y0, x1, y1 in level pixels (y = image row),
                                     // margin included (level_margin)
  UninitializedVector<float> q;      // 1 per splat
  // Splats are grouped by bucket b = 2·level + clipped, where `clipped` marks supports that reach
  // outside [near, far] or outside the periodic box (they take the partial integrals; the others
  // the cheaper full ones). Bucket b holds [bucket_begin[b], bucket_begin[b+1]).
  std::vector<std::size_t> bucket_begin;
  // Within bucket b, the splats of order tile t (the level's kSplatOrderTile² tiles, row-major)
  // are [order_begin[order_first[b] + t], order_begin[order_first[b] + t + 1]): the CPU splatter
  // takes a tile's own splats as a range and lists only those reaching into further tiles.
  std::vector<std::size_t> order_first;  // per bucket, its first entry of order_begin
  std::vector<std::size_t> order_begin;
  std::uint64_t pairs = 0;  // (particle, pixel) pairs the boxes cover
  // Σ ε(s)² q²/(h² d²) over the splats on coarse levels: column_lod_error_estimate's weight.
  double lod_error2 = 0.0;
  // Scratch of the preparation, a particle's splat and key before the splats are placed; kept
  // here so that preparing a frame part by part reuses its memory.
  struct Placed {
    float box[4];      // level pixels
    std::int32_t key;  // −1: not visible
    float pos_h[4];    // as pos_h above
    float q;
  };
  UninitializedVector<Placed> placed;
  std::size_t size() const { return q.size(); }
  int levels() const { return int(bucket_begin.size() - 1) / 2; }
  // Whether level l holds any splat (clipped or not).
  bool level_used(int l) const { return bucket_begin[2 * l] != bucket_begin[2 * l + 2]; }
  // Splats in the clipped buckets, over all levels.
  std::size_t clipped() const {
    std::size_t n = 0;
    for (int l = 0; l < levels(); ++l) n += bucket_begin[2 * l + 2] - bucket_begin[2 * l + 1];
    return n;
  }
};
// Particles the preparation numbers, culled ones included: a world frame's all, a ViewParticles
// frame's those in view (ParticleChunk::first, world_particles.h).
std::size_t column_particles(const Frame& frame);
// The splats of particles [first, last) of that numbering only, into `out`, whose arrays are
// reused (prepare_column_parts, below).
void prepare_column_splats(const Frame& frame, std::size_t first, std::size_t last,
                           ColumnSplats& out);

// The level rule of a frame (column_splats.cpp): a footprint of radius r pixels, support ρ at
// distance d, goes to the smallest level L <= max_level with r <= radius[L], or with
// ρ² <= sine2[L] d² when that level is smaller; level 0 when r_max is 0. For the GPU's placement
// of resident parts (runtime/gl/resident_column.cpp).
struct ColumnLevelRule {
  static constexpr int kMaxLevels = 31;
  double r_max = 0.0;
  int max_level = 0;
  std::array<double, kMaxLevels + 1> radius{}, sine2{};
};
ColumnLevelRule column_level_rule(const Frame& frame);

// Particles prepared and splatted at a time by both column renderers. A part's splats (76 bytes
// a particle with their scratch) are made in the memory the last part's left: at 4·10⁶
// particles one part of all of them faulted in 224 MB of fresh pages, as long as the cpu
// renderer's splatting itself on these machines, and more than that after another process had
// freed its memory (bench/results/column_cpu.md). 2^18 particles take 19 MB, within a large
// L3; the parts cost a binning and a tile pass each on the cpu, a few milliseconds, and a
// window's upload on GL. A frame of one part gives the image a single preparation gives; more
// parts change only the order of each pixel's float sums.
inline constexpr std::size_t kColumnPart = std::size_t(1) << 18;

// What a frame's parts add up to.
struct ColumnPartTotals {
  std::uint64_t pairs = 0;  // (particle, pixel) pairs
  double lod_error2 = 0.0;  // ColumnSplats::lod_error2, summed
  std::size_t clipped = 0, parts = 0;
  std::vector<bool> level_used;  // per level reached by any part: whether a part splatted there
  int levels() const { return int(level_used.size()); }
  // Adds a part whose splats fill buckets [bucket_begin[b], bucket_begin[b + 1]) (ColumnSplats'
  // grouping: bucket 2·level + clipped) and cover `pairs` pixels with `lod_error2`'s weight.
  void add(const std::vector<std::size_t>& bucket_begin, std::uint64_t pairs, double lod_error2);
  // What every column renderer reports: particle_pixel_pairs, extra["splat_levels"],
  // extra["splats_clipped"] and extra["prepare_parts"].
  void record(RenderStats& stats) const;
  // Whether level l or a coarser one holds any splat: the levels to upsample from.
  bool used_from(int l) const {
    for (int k = l; k < levels(); ++k)
      if (level_used[k]) return true;
    return false;
  }
};
// Prepares the frame's particles in parts of part_size into one ColumnSplats, whose memory each
// part reuses, and calls splat(part) for each part with any splats; adds the preparations' time
// to stats.stage_seconds["prepare"] and records what every column renderer reports:
// particle_pixel_pairs, extra["splat_levels"], extra["splats_clipped"] (supports cut by near, far
// or the box, which take the partial integrals) and extra["prepare_parts"].
ColumnPartTotals prepare_column_parts(const Frame& frame, std::size_t part_size, RenderStats& stats,
                                      const std::function<void(const ColumnSplats&)>& splat);

// Levels are summed from the coarsest down, each upsampled by 2 into the next finer one (a
// level's pixel i of the finer level sits at continuous coordinate x = i/2 − 1/4 of the coarser),
// by Lagrange interpolation of degree 7 through the kUpsampleTaps level pixels floor(x) − 3 …
// floor(x) + 4, rows and columns separately (level_margin, below, keeps them inside the level).
// Against the cubic convolution (Catmull–Rom, 4 taps, third order) the levels had before, it
// halves the level-of-detail error
// at r_max = 6-8 px (1.3e-3 -> 5.2e-4 and 4.7e-4 -> 1.7e-4 rel. L2 on a 10⁶-particle Plummer
// sphere at 1024²), so a smaller r_max reaches a given error; the footprints' limited smoothness
// (f ~ (2 − b)^3.5 at the support's edge) bounds what more taps would gain. Summing level by
// level costs 4/3 of one full-image pass in all, where upsampling each level straight to the
// image cost a pass per level.
inline constexpr int kUpsampleTaps = 8;
// Weights at fraction t ∈ [0, 1) past floor(x); they sum to 1 and interpolate (t = 0: tap 3).
inline std::array<float, kUpsampleTaps> upsample_weights(float t) {
  std::array<float, kUpsampleTaps> w{};
  for (int k = 0; k < kUpsampleTaps; ++k) {
    double p = 1.0;
    for (int j = 0; j < kUpsampleTaps; ++j)
      if (j != k) p *= (double(t) - double(j - kUpsampleTaps / 2 + 1)) / double(k - j);
    w[k] = float(p);
  }
  return w;
}

// The image's extent on level L of a W × H image: ceil(W / 2^L) × ceil(H / 2^L).
inline int level_extent(int base, int level) { return (base + (1 << level) - 1) >> level; }

// Coarse levels reach past the image by a margin on every side, and footprints cut by the
// image's border are splatted there too: the taps that upsample a level near the image's edge
// then read the level's own values, where clamping to the edge had read the edge's (a footprint
// cut by the border was off by 3-200 times an interior one's error, most of the error at
// r_max = 16: 5.1e-5 -> 3.3e-6 rel. L2 on a 10⁶-particle Plummer sphere at 1024²). Upsampling
// level L into L − 1 reaches kUpsampleTaps/2 of L's pixels past L − 1's extent, margin included,
// so m_L is the least even number >= kUpsampleTaps/2 + m_{L−1}/2: 0 (level 0 is the image),
// 4, 6, 8, 8, ... (even, so that the levels' pixel centres stay aligned: upsample_offset). The
// margins cost work where the image is small: footprints cut by the border cover them.
// Level pixel I of level L is centred on base pixel coordinate (I − m_L + 1/2) 2^L
// (Camera::pixel_ray's i + 1/2).
constexpr int level_margin(int level) {
  int m = 0;
  for (int l = 1; l <= level; ++l) {
    m = kUpsampleTaps / 2 + m / 2;
    m += m % 2;
  }
  return m;
}
static_assert(level_margin(1) == 4 && level_margin(2) == 6 && level_margin(3) == 8 &&
              level_margin(30) == 8);
// Level L's pixels, its margins included.
inline int level_size(int base, int level) {
  return level_extent(base, level) + 2 * level_margin(level);
}
// Where level L − 1's pixel i (centre i + 1/2) sits on level L: x = i/2 − 1/4 + offset, in L's
// pixel indices, offset = m_L − m_{L−1}/2 (an integer: the margins are even).
inline int upsample_offset(int level) { return level_margin(level) - level_margin(level - 1) / 2; }

}  // namespace sphstream::runtime
