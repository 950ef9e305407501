// Column mode's host preparation, shared by the GL (runtime/gl/column_splatter.h) and CPU
// (runtime/cpu/cpu_column.h) renderers: widened smoothing lengths, each particle's footprint box
// on the image and its level of the 2D level of detail, in double.
//
// 2D level of detail (RenderSettings::splat_max_radius_px = r_max): a particle whose footprint
// radius r (pixels of the final image) exceeds r_max is splatted into level L = ceil(log2(r/r_max))
// — an image 2^L times coarser, sampled at the rays through its own pixel centres — so it covers
// at most ~(2 r_max)² pixels there. Levels are upsampled (bilinear, centre-aligned, clamped to the
// edge) and summed into level 0. Particles whose support contains the eye or crosses the z = 0
// plane have no bounded footprint; they are splatted at level 0 over the whole image (exact), as
// are supports cut by a periodic box's face (a coarse level would blur the box's outline).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "runtime/core/renderer.h"

namespace sphstream::runtime {

struct ColumnSplats {
  std::vector<float> pos_h;  // 4 per splat: view x, y, z, h_eff
  std::vector<float> box;    // 4 per splat: x0, y0, x1, y1 in level pixels (y = image row)
  std::vector<float> q;      // 1 per splat
  // Splats are grouped by bucket b = 2·level + clipped, where `clipped` marks supports that reach
  // outside [near, far] or outside the periodic box (they take the partial integrals; the others
  // the cheaper full ones). Bucket b holds [bucket_begin[b], bucket_begin[b+1]).
  std::vector<std::size_t> bucket_begin;
  std::uint64_t pairs = 0;  // (particle, pixel) pairs the boxes cover
  std::size_t size() const { return q.size(); }
  int levels() const { return int(bucket_begin.size() - 1) / 2; }
};
ColumnSplats prepare_column_splats(const Frame& frame);

// Size of level L of a W × H image: ceil(W / 2^L) × ceil(H / 2^L).
inline int level_extent(int base, int level) { return (base + (1 << level) - 1) >> level; }

}  // namespace sphstream::runtime
