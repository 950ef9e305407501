// Screen-space binning of particle supports for the CPU reference renderer.
//
// A screen of `columns` × `rows` pixel rays, ray (i, j) through view-space direction
//   (u_i, v_j, 1),  u_i = (2(i+½)/columns − 1)·tan_x,  v_j = (1 − 2(j+½)/rows)·tan_y
// (camera.h, perspective_grid.h). Each particle's support sphere (centre p, radius r) gets a
// conservative rectangle of the pixels whose rays may meet it (exact tangent lines of the sphere
// in the xz and yz planes, widened by `margin_px`), and is listed in every tile of tile × tile
// pixels that its rectangle touches. Lists hold particle indices in ascending order, so sums over
// them are deterministic.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "runtime/core/view_particles.h"

namespace sphstream::runtime {

struct ScreenRays {
  int columns = 0, rows = 0;
  double tan_x = 0.0, tan_y = 0.0;
  double u(int i) const { return (2.0 * (i + 0.5) / columns - 1.0) * tan_x; }
  double v(int j) const { return (1.0 - 2.0 * (j + 0.5) / rows) * tan_y; }
};

struct PixelRect {
  int i0 = 0, i1 = -1, j0 = 0, j1 = -1;  // inclusive; empty when i1 < i0 or j1 < j0
  bool empty() const { return i1 < i0 || j1 < j0; }
};

// Conservative pixel rectangle of the rays that may meet the sphere (p, radius).
PixelRect sphere_pixel_rect(const ScreenRays& rays, double px, double py, double pz, double radius,
                            int margin_px);

class ScreenBins {
 public:
  static constexpr int kTile = 16;
  // radius[n]: support radius of particle n (2 h_eff); negative: leave the particle out.
  ScreenBins(const ScreenRays& rays, const ViewParticles& p, const std::vector<double>& radius,
             int margin_px);

  int tiles_x() const { return tiles_x_; }
  int tiles_y() const { return tiles_y_; }
  int tile_count() const { return tiles_x_ * tiles_y_; }
  // Pixel rectangle of tile t (clipped to the screen).
  PixelRect tile_rect(int t) const;
  // Particles listed in tile t.
  const std::uint32_t* begin(int t) const { return items_.data() + offsets_[t]; }
  const std::uint32_t* end(int t) const { return items_.data() + offsets_[t + 1]; }
  const PixelRect& rect(std::uint32_t n) const { return rects_[n]; }

 private:
  ScreenRays rays_;
  int tiles_x_ = 0, tiles_y_ = 0;
  std::vector<PixelRect> rects_;
  std::vector<std::uint64_t> offsets_;
  std::vector<std::uint32_t> items_;
};

}  // namespace sphstream::runtime
