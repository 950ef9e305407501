// Test scenes for the reference renderer: cameras and particle sets built directly in view space
// (camera.h: x right, y up, z depth), with fixed seeds.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "runtime/core/camera.h"
#include "runtime/core/image.h"
#include "runtime/core/view_particles.h"

namespace sphstream::runtime::test {

// Eye at the origin looking along +z, so world and view coordinates agree up to the sign of x
// (view space is left-handed); scenes below are built in view space directly.
inline Camera axis_camera(int width, int height, double tan_half_fov) {
  Camera c;
  c.eye = {0.0, 0.0, 0.0};
  c.look_at = {0.0, 0.0, 1.0};
  c.up = {0.0, 1.0, 0.0};
  c.fov_y_deg = 2.0 * std::atan(tan_half_fov) * 180.0 / std::numbers::pi;
  c.width = width;
  c.height = height;
  return c;
}

inline void add_particle(ViewParticles& p, double x, double y, double z, double h, double q,
                         double w = -1.0) {
  p.x.push_back(x);
  p.y.push_back(y);
  p.z.push_back(z);
  p.h.push_back(h);
  p.q.push_back(q);
  if (w >= 0.0) p.w.push_back(w);
}

// n particles uniform in a ball (centre c, radius R), h uniform in [h_lo, h_hi], q in [0.5, 1.5]
// (and w in [0.5, 1.5] when with_w).
inline ViewParticles random_ball(int n, double cx, double cy, double cz, double R, double h_lo,
                                 double h_hi, bool with_w, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0), h(h_lo, h_hi), m(0.5, 1.5);
  ViewParticles p;
  while (int(p.size()) < n) {
    const double x = u(rng), y = u(rng), z = u(rng);
    if (x * x + y * y + z * z > 1.0) continue;
    add_particle(p, cx + R * x, cy + R * y, cz + R * z, h(rng), m(rng), with_w ? m(rng) : -1.0);
  }
  p.value_min = p.value_max = std::nan("");
  return p;
}

// The analytic silhouette of an iso-surface sphere of radius r_iso about (0, 0, z0), drawn through
// an axis_camera with tan_half_fov at size² (RGBA image): pixel rays clear of the sampling band
// (R < r_iso − band) are opaque, none beyond r_iso is hit, and the disc's radius in pixels is
// the analytic one within 0.5 px: the sphere subtends tan φ = r/√(z0² − r²), and a disc of radius
// ρ covers πρ² pixels within a few perimeter-pixels.
inline void expect_iso_silhouette(const Image& image, const ViewTransform& view, double z0,
                                  double r_iso, double band, double tan_half_fov) {
  const int size = image.width;
  int hits = 0;
  for (int j = 0; j < size; ++j)
    for (int i = 0; i < size; ++i) {
      const glm::dvec3 dir = glm::normalize(view.pixel_ray(i, j));
      const glm::dvec3 c(0.0, 0.0, z0);
      const double R = glm::length(c - glm::dot(c, dir) * dir);
      const float alpha = image.at(i, j, 3);
      hits += alpha > 0.0f;
      if (R < r_iso - band) {
        EXPECT_EQ(alpha, 1.0f) << i << "," << j << " R = " << R;
      }
      if (R > r_iso) {
        EXPECT_EQ(alpha, 0.0f) << i << "," << j << " R = " << R;
      }
    }
  const double rho = r_iso / std::sqrt(z0 * z0 - r_iso * r_iso) / (2.0 * tan_half_fov / size);
  EXPECT_NEAR(std::sqrt(hits / std::numbers::pi), rho, 0.5);
}

}  // namespace sphstream::runtime::test
