// Column mode of the CPU reference: for each pixel ray, the exact Σ q_j F_j over the segment
// z ∈ [near, far] (line_integral.h).
//
// The ray through pixel (i, j) is z·d with d = pixel_ray(i, j); its arc length is s = z·|d|.
// A particle at c with smoothing length h (widened) passes the ray at distance R with closest
// approach at s0 = c·d̂, so the segment contributes
//     q · [g(R/h, (s_far − s0)/h) − g(R/h, (s_near − s0)/h)] / h²,
// which is q·f(R/h)/h² when the whole support lies inside [s_near, s_far]. A periodic box
// (ViewParticles::clip) narrows each ray's segment to its part inside the box.
#include <tbb/parallel_for.h>

#include <atomic>
#include <chrono>

#include "runtime/core/line_integral.h"
#include "runtime/reference/column_field.h"
#include "runtime/reference/reference_modes.h"
#include "runtime/reference/screen_bins.h"

namespace sphstream::runtime {

RenderResult render_column_reference(const Frame& frame) {
  const ViewTransform& view = frame.view;
  const ViewParticles& p = frame.particles;
  const RenderSettings& s = frame.settings;
  const int width = view.camera().width, height = view.camera().height;
  RenderResult result;
  result.image = Image(width, height, 1);

  const double kappa = view.pixel_angle();
  const std::vector<double> h = widened_smoothing(p, kappa, s.min_h_cells);
  const ScreenRays rays{width, height, view.tan_half_fov_y() * view.aspect(),
                        view.tan_half_fov_y()};
  const ScreenBins bins(rays, p, support_radii(h), 1);
  const LineIntegralTable& table = LineIntegralTable::get(s.kernel);
  const double z_near = frame.depth.z_near, z_far = frame.depth.z_far;
  std::atomic<std::uint64_t> pairs{0};

  // Unit direction of every pixel ray and its segment [s_lo, s_hi] in arc length: between the
  // near and far planes and, for a periodic box, inside the box.
  struct Ray {
    glm::dvec3 dir;
    double s_lo, s_hi;
  };
  std::vector<Ray> rays_dir(std::size_t(width) * height);
  for (int j = 0; j < height; ++j)
    for (int i = 0; i < width; ++i) {
      const glm::dvec3 d = view.pixel_ray(i, j);
      const double len = glm::length(d);
      Ray r{d / len, z_near * len, z_far * len};
      if (p.clip.enabled) {
        double t0, t1;
        p.clip.ray_interval(r.dir, t0, t1);
        r.s_lo = std::max(r.s_lo, t0);
        r.s_hi = std::min(r.s_hi, t1);
      }
      rays_dir[std::size_t(j) * width + i] = r;
    }

  const auto t_splat = std::chrono::steady_clock::now();
  tbb::parallel_for(0, bins.tile_count(), [&](int t) {
    const PixelRect tile = bins.tile_rect(t);
    const int tw = tile.i1 - tile.i0 + 1;
    std::vector<double> acc(std::size_t(tw) * (tile.j1 - tile.j0 + 1), 0.0);
    std::uint64_t tile_pairs = 0;
    for (const std::uint32_t* it = bins.begin(t); it != bins.end(t); ++it) {
      const std::uint32_t n = *it;
      const PixelRect& rc = bins.rect(n);
      const glm::dvec3 c{p.x[n], p.y[n], p.z[n]};
      const double hn = h[n], r2 = 4.0 * hn * hn, inv_h = 1.0 / hn;
      const double weight = p.q[n] * inv_h * inv_h;
      for (int j = std::max(rc.j0, tile.j0); j <= std::min(rc.j1, tile.j1); ++j)
        for (int i = std::max(rc.i0, tile.i0); i <= std::min(rc.i1, tile.i1); ++i) {
          const Ray& ray = rays_dir[std::size_t(j) * width + i];
          if (!(ray.s_hi > ray.s_lo)) continue;
          const glm::dvec3& dir = ray.dir;
          const double s0 = glm::dot(c, dir);
          const glm::dvec3 off = c - s0 * dir;
          const double R2 = glm::dot(off, off);
          if (R2 >= r2) continue;
          ++tile_pairs;
          const double b = std::sqrt(R2) * inv_h, u0 = s0 * inv_h;
          const double u_near = ray.s_lo * inv_h - u0, u_far = ray.s_hi * inv_h - u0;
          const double F = (u_near <= -2.0 && u_far >= 2.0)
                               ? table.full(b)
                               : table.partial(b, u_far) - table.partial(b, u_near);
          acc[std::size_t(j - tile.j0) * tw + (i - tile.i0)] += weight * F;
        }
    }
    for (int j = tile.j0; j <= tile.j1; ++j)
      for (int i = tile.i0; i <= tile.i1; ++i)
        result.image.at(i, j) = float(acc[std::size_t(j - tile.j0) * tw + (i - tile.i0)]);
    pairs += tile_pairs;
  });
  result.stats.stage_seconds["splat"] =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_splat).count();
  result.stats.particle_pixel_pairs = pairs;
  result.stats.grid_columns = width;
  result.stats.grid_rows = height;
  return result;
}

}  // namespace sphstream::runtime
