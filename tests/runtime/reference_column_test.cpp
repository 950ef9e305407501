// Column mode of the reference renderer: exact against brute force with closed-form line
// integrals, against the analytic column density of a Plummer sphere, and the empty frustum.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <numbers>

#include "generate/plummer.h"
#include "plummer_column.h"
#include "quadrature.h"
#include "runtime/reference/reference_renderer.h"
#include "scene_fixture.h"

namespace sphstream::runtime {
namespace {

// Every pixel against Σ_j q_j ∫_{s_near}^{s_far} W ds in closed form over ALL particles (no
// binning), with a depth range that cuts through the cloud so that many particles straddle near
// and far. Tolerance: the tables' 1e-9·f(0) per particle (twice for a difference of partials)
// summed over the particles, plus float32 output rounding (6e-8 relative).
// Renders a scene in column mode and checks every pixel against brute force.
void expect_column_matches_brute_force(const ViewTransform& view, const ViewParticles& p,
                                       const DepthRange& depth, KernelType kernel) {
  RenderSettings s;
  s.kernel = kernel;
  const RenderResult res = ReferenceRenderer().render({view, p, depth, s});
  ASSERT_EQ(res.image.channels, 1);
  const int width = view.camera().width, height = view.camera().height;
  const double kappa = 2.0 * view.tan_half_fov_y() / height;
  const double f0 = test::closed_line_integral(kernel, 0.0, -2, 2);
  int nonzero = 0;
  for (int j = 0; j < height; ++j)
    for (int i = 0; i < width; ++i) {
      const glm::dvec3 d = view.pixel_ray(i, j);
      const double len = glm::length(d);
      double sum = 0.0, bound = 0.0;
      for (std::size_t n = 0; n < p.size(); ++n) {
        const double h = widened_h(p.h[n], p.z[n], kappa, s.min_h_cells);
        const glm::dvec3 c(p.x[n], p.y[n], p.z[n]);
        const double s0 = glm::dot(c, d) / len;
        const double R = glm::length(c - s0 * d / len);
        sum += p.q[n] / (h * h) *
               test::closed_line_integral(kernel, R / h, (depth.z_near * len - s0) / h,
                                          (depth.z_far * len - s0) / h);
        bound += p.q[n] / (h * h) * 2e-9 * f0;
      }
      nonzero += sum > 0.0;
      EXPECT_NEAR(res.image.at(i, j), sum, 1e-7 * sum + bound) << i << "," << j;
    }
  EXPECT_GT(nonzero, width * height / 2);
  EXPECT_GT(res.stats.particle_pixel_pairs, 0u);
  EXPECT_EQ(res.stats.backend, "reference");
}

// Every pixel against Σ_j q_j ∫_{s_near}^{s_far} W ds in closed form over ALL particles (no
// binning), with a depth range that cuts through the cloud so that many particles straddle near
// and far. Tolerance: the tables' 1e-9·f(0) per particle (twice for a difference of partials)
// summed over the particles, plus float32 output rounding (6e-8 relative).
TEST(ReferenceColumn, MatchesBruteForceWithNearFarStraddling) {
  for (KernelType kernel : {KernelType::CubicSplineM4, KernelType::WendlandC2}) {
    const ViewTransform view(test::axis_camera(48, 40, 0.3));
    ViewParticles p = test::random_ball(300, 0.2, -0.1, 6.0, 1.5, 0.02, 0.5, false, 7);
    test::add_particle(p, 0.0, 0.0, 5.0, 0.004, 1.0);  // far below a pixel: widened
    expect_column_matches_brute_force(view, p, {5.2, 6.9, false}, kernel);
  }
}

// The camera inside the data: particles whose supports contain the eye or cross the z = 0 plane
// (their projected bound is the whole screen), a near plane close to the eye.
TEST(ReferenceColumn, MatchesBruteForceWithCameraInsideTheData) {
  const ViewTransform view(test::axis_camera(40, 32, 0.5));
  ViewParticles p = test::random_ball(150, 0.0, 0.0, 0.5, 2.0, 0.1, 0.6, false, 21);
  test::add_particle(p, 0.05, -0.02, 0.1, 0.4, 2.0);  // the eye inside its support
  expect_column_matches_brute_force(view, p, {0.02, 3.0, false}, KernelType::CubicSplineM4);
}

// The analytic Plummer column density (plummer_column.h), exact renderer: the bound there is
// Poisson noise and kernel smoothing only.
TEST(ReferenceColumn, PlummerSphereMatchesAnalyticColumnDensity) {
  ReferenceRenderer renderer;
  test::expect_plummer_column_density(renderer, RenderSettings{}, "reference");
}

TEST(ReferenceColumn, EmptyFrustumGivesBlackImage) {
  formats::ParticleBatch batch;
  batch.x = {0.0, 1.0};
  batch.y = {0.0, 0.5};
  batch.z = {-5.0, -7.0};  // behind the eye (which looks along +z)
  batch.h = {0.5, 0.5};
  batch.mass = {1.0, 1.0};
  const ViewTransform view(test::axis_camera(32, 24, 0.4));
  for (RenderMode mode : {RenderMode::Column, RenderMode::Dvr, RenderMode::Iso}) {
    RenderSettings s;
    s.mode = mode;
    s.iso_values = {0.1};
    const ViewParticles p = make_view_particles(batch, view, s.field, "behind");
    EXPECT_EQ(p.size(), 0u);
    const DepthRange depth = fit_depth_range(p);
    EXPECT_TRUE(depth.empty);
    const RenderSettings rs = resolve_settings(s, p, depth);
    const RenderResult res = ReferenceRenderer().render({view, p, depth, rs});
    EXPECT_EQ(res.image.width, 32);
    EXPECT_EQ(res.image.height, 24);
    EXPECT_EQ(res.image.channels, mode == RenderMode::Column ? 1 : 4);
    for (float v : res.image.pixels) ASSERT_EQ(v, 0.0f);
  }
}

}  // namespace
}  // namespace sphstream::runtime
