// Column mode on the GPU: no 3D grid. Each particle's exact line integral (LineIntegralTable,
// clipped to [near, far] with the partial table) is splatted into an R32F image with additive
// blending, evaluated at the pixel-centre rays.
//
// 2D level of detail (RenderSettings::splat_max_radius_px = r_max): a particle whose footprint
// radius r (pixels of the final image) exceeds r_max is splatted into level L = ceil(log2(r/r_max))
// — an image 2^L times coarser, sampled at the rays through its own pixel centres — so it covers
// at most ~(2 r_max)² pixels there. Levels are upsampled (bilinear, centre-aligned) and summed
// into level 0. Particles whose support contains the eye or crosses the z = 0 plane have no
// bounded footprint; they are splatted at level 0 over the whole image (exact).
#pragma once

#include "runtime/core/image.h"
#include "runtime/core/renderer.h"
#include "runtime/gl/render_context.h"

namespace sphstream::runtime::gl {

// Host-side preparation, in double: widened h, footprint boxes, levels; exposed for tests.
struct ColumnSplats {
  std::vector<float> pos_h;  // 4 per splat: view x, y, z, h_eff
  std::vector<float> box;    // 4 per splat: x0, y0, x1, y1 in level pixels (y = image row)
  std::vector<float> q;      // 1 per splat
  // Splats are grouped by bucket b = 2·level + clipped, where `clipped` marks supports that reach
  // outside [near, far] (they take the partial integrals; the others the cheaper full ones, a
  // separate shader variant so llvmpipe does not execute both paths). Bucket b holds
  // [bucket_begin[b], bucket_begin[b+1]).
  std::vector<std::size_t> bucket_begin;
  std::uint64_t pairs = 0;  // (particle, pixel) pairs the boxes cover
  std::size_t size() const { return q.size(); }
  int levels() const { return int(bucket_begin.size() - 1) / 2; }
};
ColumnSplats prepare_column_splats(const Frame& frame);

Image render_column(RenderContext& rc, const Frame& frame, RenderStats& stats);

}  // namespace sphstream::runtime::gl
