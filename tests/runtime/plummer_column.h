// The analytic column density of a Plummer sphere as a check of any renderer's column mode
// (the reference's, tests/runtime; the cpu renderer's, tests/cpu).
#pragma once

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include "generate/plummer.h"
#include "runtime/core/kernel.h"
#include "runtime/core/renderer.h"
#include "runtime/core/view_particles.h"
#include "runtime/scene_fixture.h"

namespace sphstream::runtime::test {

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
inline void expect_plummer_column_density(Renderer& renderer, const RenderSettings& s,
                                          const char* label) {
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
  const ViewParticles p = make_view_particles(batch, view, s.field, "plummer");
  const DepthRange depth = fit_depth_range(p);
  ASSERT_FALSE(depth.empty);
  const auto start = std::chrono::steady_clock::now();
  const RenderResult res = renderer.render({view, p, depth, s});
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("%s: plummer column 1e5 particles %dx%d: %.2f s, %.3g pairs\n", label, size, size,
              seconds, double(res.stats.particle_pixel_pairs));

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
    EXPECT_NEAR(got / want, 1.0, tol)
        << label << ": ring [" << edges[r] << ", " << edges[r + 1] << ")";
    std::printf("ring [%.1f, %.1f): rendered/analytic = %.4f  (tolerance %.4f)\n", edges[r],
                edges[r + 1], got / want, tol);
  }
}

}  // namespace sphstream::runtime::test
