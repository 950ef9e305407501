// Column mode of the reference renderer: exact against brute force with closed-form line
// integrals, against the analytic column density of a Plummer sphere, and the empty frustum.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <numbers>

#include "generate/plummer.h"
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

// Plummer sphere, M = a = 1, N = 1e5, truncated at r_t = 10a (make_plummer samples X ∈ (0, f_t),
// equal masses M/N, so inside r_t the sampled density is ρ(r)/f_t). h = η (m/ρ(r))^{1/3},
// η = 1.2, from the analytic density. The camera sits 20a away; for a spherically symmetric
// density the integral along any line depends only on its distance R from the centre, so each
// pixel ray's expected value is the truncated column density
//   Σ_t(R) = (1/f_t) (3Ma²/4π) ∫_{−s_t}^{s_t} (A² + s²)^{−5/2} ds,  A² = a² + R², s_t² = r_t² − R²,
//          = (1/f_t) (3Ma²/4π) · 2 s_t (2 s_t² + 3A²) / (3 A⁴ (A² + s_t²)^{3/2})
// (→ M a²/(π A⁴) as r_t → ∞). Pixels are averaged in rings of R. Tolerance per ring:
//  - Poisson noise: the ring's mean is set by the particles projected into it, N_ring ≈
//    (mass in the ring's cylinder)/m, relative σ = 1/√N_ring; we allow 4σ;
//  - kernel smoothing: the SPH column density is Σ convolved with the projected kernel, whose
//    second moment is (2/3) c_W h² (c_W = kernel_variance), a relative bias of
//    (c_W h²/6) |∇²Σ/Σ|, ∇²Σ/Σ = (16R² − 8a²)/(a² + R²)² for the Plummer profile; we take h
//    (widened) at r = A, larger than the h of most of the column's mass (h grows outwards).
TEST(ReferenceColumn, PlummerSphereMatchesAnalyticColumnDensity) {
  gen::PlummerOptions opt;
  opt.n = 100000;
  opt.seed = 11;
  opt.truncation = 10.0;
  opt.compute_sph = false;
  formats::ParticleBatch batch = gen::make_plummer(opt);
  const double m = 1.0 / opt.n, eta = 1.2, a = 1.0;
  batch.h.resize(batch.size());
  for (std::size_t n = 0; n < batch.size(); ++n) {
    const double r =
        std::sqrt(batch.x[n] * batch.x[n] + batch.y[n] * batch.y[n] + batch.z[n] * batch.z[n]);
    batch.h[n] = eta * std::cbrt(m / gen::plummer_density(1.0, a, r));
  }
  const int size = 128;
  const double tan_half = 3.0 / 20.0;  // ±3a across the image at the centre
  Camera cam = test::axis_camera(size, size, tan_half);
  cam.eye = {0.0, 0.0, -20.0};
  cam.look_at = {0.0, 0.0, 0.0};
  const ViewTransform view(cam);
  RenderSettings s;
  const ViewParticles p = make_view_particles(batch, view, s.field, "plummer");
  const DepthRange depth = fit_depth_range(p);
  ASSERT_FALSE(depth.empty);
  const auto start = std::chrono::steady_clock::now();
  const RenderResult res = ReferenceRenderer().render({view, p, depth, s});
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("plummer column 1e5 particles %dx%d: %.2f s, %.3g pairs\n", size, size, seconds,
              double(res.stats.particle_pixel_pairs));

  const double f_t = gen::plummer_truncated_fraction(opt.truncation);
  const double rt = opt.truncation * a;
  auto expected = [&](double R) {
    const double A2 = a * a + R * R, st = std::sqrt(rt * rt - R * R);
    return 3.0 * a * a / (4.0 * std::numbers::pi) * 2.0 * st * (2.0 * st * st + 3.0 * A2) /
           (3.0 * A2 * A2 * std::pow(A2 + st * st, 1.5)) / f_t;
  };
  const double kappa = 2.0 * tan_half / size;
  const double pixel_area = std::pow(kappa * 20.0, 2);  // at the centre's depth
  const std::vector<double> edges = {0.0, 0.2, 0.4, 0.7, 1.0, 1.4, 1.9, 2.5};
  for (std::size_t r = 0; r + 1 < edges.size(); ++r) {
    double got = 0.0, want = 0.0;
    int count = 0;
    for (int j = 0; j < size; ++j)
      for (int i = 0; i < size; ++i) {
        const glm::dvec3 dir = glm::normalize(view.pixel_ray(i, j));
        const glm::dvec3 c = view.to_view({0, 0, 0});
        const double R = glm::length(c - glm::dot(c, dir) * dir);
        if (R < edges[r] || R >= edges[r + 1]) continue;
        got += res.image.at(i, j);
        want += expected(R);
        ++count;
      }
    ASSERT_GT(count, 20);
    const double n_ring = want * pixel_area / m;
    const double Rm = 0.5 * (edges[r] + edges[r + 1]), A = std::sqrt(a * a + Rm * Rm);
    const double h = std::max(eta * std::cbrt(m / gen::plummer_density(1.0, a, A)), kappa * 20.0);
    const double lap = std::fabs(16.0 * Rm * Rm - 8.0 * a * a) / std::pow(a * a + Rm * Rm, 2);
    const double tol = 4.0 / std::sqrt(n_ring) + kernel_variance(s.kernel) * h * h / 6.0 * lap;
    EXPECT_NEAR(got / want, 1.0, tol) << "ring [" << edges[r] << ", " << edges[r + 1] << ")";
    std::printf("ring [%.1f, %.1f): rendered/analytic = %.4f  (tolerance %.4f)\n", edges[r],
                edges[r + 1], got / want, tol);
  }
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
