// dvr / iso / mixed modes and the resampling of the reference renderer: exact field at the grid
// vertices, the analytic iso-surface of a single particle, DVR without absorption against the
// column density, and the compositing identities of mixed mode and early ray termination.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "runtime/core/compositing.h"
#include "runtime/reference/reference_renderer.h"
#include "scene_fixture.h"

namespace sphstream::runtime {
namespace {

// reference_resample against the brute-force reference_field at every vertex of a slab; the
// two differ only in rounding (summation order, r·(1/h) against r/h): 1e-12 relative, plus, for
// a vertex near the edge of a support where W ∝ (2 − q)³ loses relative precision, an absolute
// 1e-14 of the largest single-particle peak q_j w(0)/h_j³ (|dW/dq|·ulp(q) per particle).
TEST(ReferenceResample, EqualsFieldAtVertices) {
  const ViewTransform view(test::axis_camera(32, 28, 0.35));
  const ViewParticles p = test::random_ball(300, 0.1, 0.2, 5.0, 1.2, 0.01, 0.4, true, 3);
  RenderSettings s;
  s.field.normalize = true;
  const DepthRange depth = fit_depth_range(p);
  const PerspectiveGrid grid(view, depth.z_near, depth.z_far);
  double peak = 0.0, peak_w = 0.0;
  for (std::size_t n = 0; n < p.size(); ++n) {
    const double h = widened_h(p.h[n], p.z[n], grid.kappa(), s.min_h_cells);
    peak = std::max(peak, p.q[n] * kernel_W(s.kernel, 0.0, h));
    peak_w = std::max(peak_w, p.w[n] * kernel_W(s.kernel, 0.0, h));
  }
  const int k0 = grid.slices() / 4, k1 = std::min(k0 + 20, grid.slices());
  ASSERT_GT(k1 - k0, 10);
  const GridSamples g = reference_resample({view, p, depth, s}, grid, k0, k1);
  ASSERT_EQ(g.numerator.size(), std::size_t((k1 - k0) * 32 * 28));
  ASSERT_EQ(g.denominator.size(), g.numerator.size());
  int nonzero = 0;
  for (int k = k0; k < k1; ++k)
    for (int j = 0; j < 28; ++j)
      for (int i = 0; i < 32; ++i) {
        double den = 0.0;
        const double num = reference_field(p, s, grid.kappa(), grid.vertex(i, j, k), &den);
        const std::size_t at = g.index(i, j, k);
        EXPECT_NEAR(g.numerator[at], num, 1e-12 * num + 1e-14 * peak) << i << "," << j << "," << k;
        EXPECT_NEAR(g.denominator[at], den, 1e-12 * den + 1e-14 * peak_w)
            << i << "," << j << "," << k;
        nonzero += num > 0.0;
      }
  EXPECT_GT(nonzero, 1000);
  // Raw mode leaves the denominator empty.
  s.field.normalize = false;
  EXPECT_TRUE(reference_resample({view, p, depth, s}, grid, k0, k0 + 2).denominator.empty());
}

// ε = emission·α·rgb with rgb = 1 and α = t: emission linear in the field.
constexpr const char* kWhiteRamp =
    R"({"points": [{"t": 0, "rgb": [1, 1, 1], "alpha": 0}, {"t": 1, "rgb": [1, 1, 1], "alpha": 1}]})";

// One M4 particle, h = 1, q = 1, at depth z0 = 10 on the central ray of a 65 × 65 image; the
// raw field is W(r, 1), so the iso-surface W = W(1.2) is the sphere r_iso = 1.2.
class SingleParticleIso : public ::testing::Test {
 protected:
  static constexpr int kSize = 65;
  static constexpr double kTan = 0.25, kZ0 = 10.0, kRiso = 1.2;
  SingleParticleIso() : view(test::axis_camera(kSize, kSize, kTan)) {
    test::add_particle(p, 0.0, 0.0, kZ0, 1.0, 1.0);
    depth = fit_depth_range(p);
    s.mode = RenderMode::Iso;
    s.tf = "gray";
    s.range_min = 0.0;
    s.range_max = 0.1;
    s.iso_values = {kernel_W(KernelType::CubicSplineM4, kRiso, 1.0)};
    s = resolve_settings(s, p, depth);
  }
  ViewTransform view;
  ViewParticles p;
  DepthRange depth;
  RenderSettings s;
};

TEST_F(SingleParticleIso, HitDepthOnTheCentralRay) {
  s.iso_opacity = 0.5;  // see both the front and the back crossing
  const ReferenceRay ray = reference_trace_ray({view, p, depth, s}, kSize / 2, kSize / 2);
  ASSERT_EQ(ray.hit_depths.size(), 2u);
  // The crossing is found by linear interpolation between vertices Δz = κ z apart: for a root z*
  // of a smooth s(z) the error is at most Δz²/8 · max|s''/s'|. On the ray s = w(|z − z0|) with
  // w = (2 − q)³/(4π) near q = 1.2, |s''/s'| = 2/(2 − q) <= 2/(0.8 − Δz).
  const PerspectiveGrid grid(view, depth.z_near, depth.z_far);
  for (int side = 0; side < 2; ++side) {
    const double z_true = side == 0 ? kZ0 - kRiso : kZ0 + kRiso;
    const double dz = grid.kappa() * z_true * 1.01;
    const double tol = dz * dz / 8.0 * 2.0 / (0.8 - dz);
    EXPECT_NEAR(ray.hit_depths[side], z_true, tol) << "side " << side;
  }
  // Two surfaces of opacity 0.5 leave T = 1/4. The normal is along the central ray (the lateral
  // differences cancel by symmetry), so |n̂·l̂| = 1 in front and behind and the shaded colour is
  // c·(ka + kd) + ks (Blinn–Phong at the highlight's peak), c = t(v) = v/0.1:
  // C = 0.5·shaded + 0.5·0.5·shaded.
  EXPECT_NEAR(ray.transmittance, 0.25, 1e-15);
  const double c = s.iso_values[0] / 0.1;
  const double shaded = c * (kAmbient + kDiffuse) + kSpecular;
  EXPECT_NEAR(ray.r, 0.75 * shaded, 1e-6);  // 1e-6: the float baked table
  EXPECT_NEAR(ray.g, ray.b, 1e-15);
}

TEST_F(SingleParticleIso, SilhouetteHasTheAnalyticRadius) {
  const RenderResult res = ReferenceRenderer().render({view, p, depth, s});
  ASSERT_EQ(res.image.channels, 4);
  // A pixel ray at distance R from the particle crosses the sphere iff R < r_iso; sampling can
  // miss a grazing crossing only where the field's peak along the ray, W(R), exceeds v by less
  // than the sampling deficit (Δs/2)²/2 · |∂²s/∂t²| <= (Δs/2)²/2 · |w'(R)|/R, i.e. for
  // R > r_iso − deficit/|w'| — well under 0.002 here. Beyond r_iso no vertex reaches v.
  const PerspectiveGrid grid(view, depth.z_near, depth.z_far);
  const double ds = grid.kappa() * kZ0 * 1.05;
  const double w1 = std::fabs(kernel_dw_dq(KernelType::CubicSplineM4, kRiso));
  // Field deficit over |w'(R)|, with a safety factor 2: the band of R where a miss is allowed.
  const double band = 2.0 * (ds / 2) * (ds / 2) / 2.0 * (w1 / kRiso) / w1;
  test::expect_iso_silhouette(res.image, view, kZ0, kRiso, band, kTan);
  // Central pixel: facing the light, colour t(v)·(ka + kd) + ks.
  EXPECT_NEAR(res.image.at(kSize / 2, kSize / 2, 0),
              s.iso_values[0] / 0.1 * (kAmbient + kDiffuse) + kSpecular, 1e-6);
  EXPECT_EQ(res.image.at(kSize / 2, kSize / 2, 3), 1.0f);
}

// Shading uses the gradient from central differences in grid index space mapped through
// J^{-T}: on the sphere the normal is radial, so a ray at distance R from the centre sees
// |n̂·l̂| = √(r_iso² − R²)/r_iso and the Blinn–Phong colour t(v)·(ka + kd|n̂·l̂|) + ks|n̂·l̂|^32.
// Errors: the central difference over one cell (Δ ≈ 0.077) of a profile varying on the scale
// 2 − q = 0.8, relative ~(Δ/0.8)²/6 ≈ 2e-3 in the gradient, and the interpolation of the normal
// between vertices, ~(Δ/r_iso)²; away from grazing rays (R <= 0.85 r_iso) the shade is good to
// 0.01 (the highlight's slope 32·ks·|n̂·l̂|^31 times the error sin θ·δθ of |n̂·l̂| stays below
// ~2e-3 of the colour). A wrong mapping (J^{-1} or none) tilts the normals by the columns' slope
// |u| ≈ 0.1 and fails this.
TEST_F(SingleParticleIso, ShadingUsesPerspectivelyCorrectNormals) {
  const RenderResult res = ReferenceRenderer().render({view, p, depth, s});
  const double c = s.iso_values[0] / 0.1;
  int checked = 0;
  for (int j : {kSize / 2, 20, 41})
    for (int i = 0; i < kSize; ++i) {
      const glm::dvec3 dir = glm::normalize(view.pixel_ray(i, j));
      const glm::dvec3 centre(0.0, 0.0, kZ0);
      const double R = glm::length(centre - glm::dot(centre, dir) * dir);
      if (R > 0.85 * kRiso) continue;
      const double n_dot_l = std::sqrt(kRiso * kRiso - R * R) / kRiso;
      EXPECT_NEAR(res.image.at(i, j, 0) / c, blinn_phong({c, c, c}, n_dot_l)[0] / c, 0.01)
          << i << "," << j << " R = " << R;
      ++checked;
    }
  EXPECT_GT(checked, 40);
}

// DVR with σ = 0 and ε(s) = s (white TF with α = t over [0, S], emission S) is the trapezoidal rule
// for ∫ s dl on the geometric grid; the column mode integrates the same (equally widened) kernels
// exactly. Error of the trapezoid per pixel, summed over particles:
//  - the step grows geometrically, Δs ≈ κ s, which leaves −(1/12)∫Δ² s'' dl = −(κ²/6)∫ s dl
//    (by parts), a relative κ²/6;
//  - each particle's profile along the ray is C² with jumps in its third derivative at q = 1 and
//    q = 2 (M4: w''' jumps by 6/π and 1.5/π); by Euler–Maclaurin a jump J costs at most
//    Δ⁴|J|/720, two of each along a ray: ≤ q/h² · 0.0066 (Δ/h)⁴.
// We allow twice their sum, plus float32 rounding (1e-6 relative, the baked table and output).
TEST(ReferenceDvr, ZeroAbsorptionReproducesColumnDensity) {
  const int size = 64;
  const double tan_half = 0.15;
  const ViewTransform view(test::axis_camera(size, size, tan_half));
  const ViewParticles p = test::random_ball(300, 0.0, 0.0, 10.0, 1.0, 0.35, 0.6, false, 5);
  const DepthRange depth = fit_depth_range(p);
  RenderSettings col;
  col.mode = RenderMode::Column;
  const RenderResult column = ReferenceRenderer().render({view, p, depth, col});

  double peak = 0.0;  // an upper bound of the field anywhere: Σ q w(0)/h³
  for (std::size_t n = 0; n < p.size(); ++n) peak += p.q[n] * kernel_W(col.kernel, 0.0, p.h[n]);
  RenderSettings dvr = col;
  dvr.mode = RenderMode::Dvr;
  dvr.tf = kWhiteRamp;
  dvr.range_min = 0.0;
  dvr.range_max = peak;
  dvr.emission = peak;
  dvr.absorption = 0.0;
  dvr = resolve_settings(dvr, p, depth);
  const RenderResult image = ReferenceRenderer().render({view, p, depth, dvr});

  const double kappa = 2.0 * tan_half / size;
  double worst = 0.0, worst_bright = 0.0;
  for (int j = 0; j < size; ++j)
    for (int i = 0; i < size; ++i) {
      const glm::dvec3 d = view.pixel_ray(i, j);
      double bound = 0.0;
      for (std::size_t n = 0; n < p.size(); ++n) {
        const double h = widened_h(p.h[n], p.z[n], kappa, col.min_h_cells);
        const double delta = kappa * (p.z[n] + 2.0 * h) * glm::length(d) / h;
        bound += p.q[n] / (h * h) * 0.0066 * std::pow(delta, 4);
      }
      const double want = column.image.at(i, j);
      const double tol = 2.0 * (bound + kappa * kappa / 6.0 * want) + 1e-6 * want;
      EXPECT_NEAR(image.image.at(i, j, 0), want, tol) << i << "," << j;
      EXPECT_EQ(image.image.at(i, j, 1), image.image.at(i, j, 0));
      EXPECT_EQ(image.image.at(i, j, 3), 0.0f);  // σ = 0: fully transparent
      const double rel = want > 0 ? std::fabs(image.image.at(i, j, 0) / want - 1.0) : 0.0;
      worst = std::max(worst, rel);
      if (want > 0.1 * column.image.at(size / 2, size / 2))
        worst_bright = std::max(worst_bright, rel);
    }
  std::printf("dvr vs column: worst relative difference %.3g (%.3g where > 10%% of the peak)\n",
              worst, worst_bright);
  EXPECT_GT(column.image.at(size / 2, size / 2), 0.0f);
}

// Splitting a segment at an iso crossing composites the same volume (e^{−σfL}e^{−σ(1−f)L} =
// e^{−σL}), so mixed mode with transparent surfaces equals DVR to rounding.
TEST(ReferenceMixed, TransparentSurfacesEqualDvr) {
  const ViewTransform view(test::axis_camera(40, 32, 0.3));
  const ViewParticles p = test::random_ball(200, 0.0, 0.0, 6.0, 1.0, 0.1, 0.4, true, 9);
  const DepthRange depth = fit_depth_range(p);
  RenderSettings s;
  s.mode = RenderMode::Dvr;
  s.tf = "magma";
  s.field.normalize = false;
  s.range_min = 0.0;
  s.range_max = 20.0;
  s = resolve_settings(s, p, depth);
  const RenderResult dvr = ReferenceRenderer().render({view, p, depth, s});
  s.mode = RenderMode::Mixed;
  s.iso_values = {2.0, 5.0};
  s.iso_opacity = 0.0;
  const RenderResult mixed = ReferenceRenderer().render({view, p, depth, s});
  for (std::size_t n = 0; n < dvr.image.pixels.size(); ++n)
    ASSERT_NEAR(mixed.image.pixels[n], dvr.image.pixels[n], 1e-6 * (1.0 + dvr.image.pixels[n]));
  // With opaque surfaces the segment of the first crossing ends the ray (later crossings in the
  // same segment add nothing).
  s.iso_opacity = 1.0;
  const ReferenceRay ray = reference_trace_ray({view, p, depth, s}, 20, 16);
  ASSERT_FALSE(ray.hit_depths.empty());
  EXPECT_EQ(ray.transmittance, 0.0);
  const PerspectiveGrid grid(view, depth.z_near, depth.z_far);
  EXPECT_EQ(ray.last_slice, int(std::floor(grid.slice_of_depth(ray.hit_depths[0]))) + 1);
}

// Early termination stops a ray after the first segment that leaves T < min_transmittance; what
// it drops is at most T_stop · (the rest of the ray's emission), so the image differs from the
// untruncated one by less than min_transmittance · (emission · path length); and slabs behind
// the opaque core are skipped.
TEST(ReferenceDvr, EarlyRayTermination) {
  // A narrow view (±0.35 at z = 7) that the dense ball fills, so that every ray is stopped.
  const ViewTransform view(test::axis_camera(32, 32, 0.05));
  const ViewParticles p = test::random_ball(400, 0.0, 0.0, 8.0, 1.0, 0.2, 0.3, false, 13);
  const DepthRange depth = fit_depth_range(p);
  RenderSettings s;
  s.mode = RenderMode::Dvr;
  s.tf = "viridis";
  s.range_min = 0.0;
  s.range_max = 1.0;  // the core saturates: α = 1
  s.absorption = 50.0;
  s.slab_slices = 8;
  s.min_transmittance = 0.0;
  s = resolve_settings(s, p, depth);
  const RenderResult full = ReferenceRenderer().render({view, p, depth, s});
  s.min_transmittance = 1e-3;
  const RenderResult cut = ReferenceRenderer().render({view, p, depth, s});
  const double path = (depth.z_far - depth.z_near) * 1.1;  // |d| <= 1.03 here
  for (std::size_t n = 0; n < full.image.pixels.size(); ++n)
    ASSERT_NEAR(cut.image.pixels[n], full.image.pixels[n], 1e-3 * s.emission * path + 1e-6);
  const ReferenceRay centre = reference_trace_ray({view, p, depth, s}, 16, 16);
  EXPECT_LT(centre.transmittance, 1e-3);
  EXPECT_LT(centre.last_slice, int(centre.samples.size()) - 1);
  EXPECT_GT(cut.stats.slabs_skipped, 0) << "total " << cut.stats.slabs_total;
  EXPECT_EQ(full.stats.slabs_skipped, 0);
}

}  // namespace
}  // namespace sphstream::runtime
