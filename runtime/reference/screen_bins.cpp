// Conservative projected bounds of support spheres and their tile lists (screen_bins.h).
#include "runtime/reference/screen_bins.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "runtime/core/brick_grid.h"

namespace sphstream::runtime {

PixelRect sphere_pixel_rect(const ScreenRays& rays, double px, double py, double pz, double radius,
                            int margin_px) {
  if (!(pz + radius > 0.0)) return PixelRect{};  // wholly behind the eye
  PixelRect rect{0, rays.columns - 1, 0, rays.rows - 1};
  double lo, hi;
  // Continuous pixel index of the ray with slope c: the inverse of ScreenRays::u / v. A small
  // relative slack covers rounding in the tangent formula.
  const double slack = 1e-9;
  if (disc_slope_range(px, pz, radius, lo, hi)) {
    const double a = (lo / rays.tan_x + 1.0) * 0.5 * rays.columns - 0.5;
    const double b = (hi / rays.tan_x + 1.0) * 0.5 * rays.columns - 0.5;
    const double s = slack * (1.0 + std::fabs(a) + std::fabs(b));
    rect.i0 = std::max(rect.i0, int(std::max(-1e9, std::ceil(a - s))) - margin_px);
    rect.i1 = std::min(rect.i1, int(std::min(1e9, std::floor(b + s))) + margin_px);
  }
  if (disc_slope_range(py, pz, radius, lo, hi)) {
    // Rows grow downwards: the largest slope is the smallest row.
    const double a = (1.0 - hi / rays.tan_y) * 0.5 * rays.rows - 0.5;
    const double b = (1.0 - lo / rays.tan_y) * 0.5 * rays.rows - 0.5;
    const double s = slack * (1.0 + std::fabs(a) + std::fabs(b));
    rect.j0 = std::max(rect.j0, int(std::max(-1e9, std::ceil(a - s))) - margin_px);
    rect.j1 = std::min(rect.j1, int(std::min(1e9, std::floor(b + s))) + margin_px);
  }
  return rect;
}

ScreenBins::ScreenBins(const ScreenRays& rays, const ViewParticles& p,
                       const std::vector<double>& radius, int margin_px)
    : rays_(rays),
      tiles_x_((rays.columns + kTile - 1) / kTile),
      tiles_y_((rays.rows + kTile - 1) / kTile) {
  const std::size_t n = p.size();
  rects_.resize(n);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n), [&](const auto& r) {
    for (std::size_t k = r.begin(); k != r.end(); ++k)
      rects_[k] = radius[k] < 0.0
                      ? PixelRect{}
                      : sphere_pixel_rect(rays, p.x[k], p.y[k], p.z[k], radius[k], margin_px);
  });
  // Two passes: count per tile, then fill in particle order.
  offsets_.assign(std::size_t(tile_count()) + 1, 0);
  auto for_tiles = [&](const PixelRect& rc, auto&& fn) {
    if (rc.empty()) return;
    for (int ty = rc.j0 / kTile; ty <= rc.j1 / kTile; ++ty)
      for (int tx = rc.i0 / kTile; tx <= rc.i1 / kTile; ++tx) fn(ty * tiles_x_ + tx);
  };
  for (std::size_t k = 0; k < n; ++k) for_tiles(rects_[k], [&](int t) { ++offsets_[t + 1]; });
  for (int t = 0; t < tile_count(); ++t) offsets_[t + 1] += offsets_[t];
  items_.resize(offsets_.back());
  std::vector<std::uint64_t> fill(offsets_.begin(), offsets_.end() - 1);
  for (std::size_t k = 0; k < n; ++k)
    for_tiles(rects_[k], [&](int t) { items_[fill[t]++] = std::uint32_t(k); });
}

PixelRect ScreenBins::tile_rect(int t) const {
  const int tx = t % tiles_x_, ty = t / tiles_x_;
  return {tx * kTile, std::min(rays_.columns, (tx + 1) * kTile) - 1, ty * kTile,
          std::min(rays_.rows, (ty + 1) * kTile) - 1};
}

}  // namespace sphstream::runtime
