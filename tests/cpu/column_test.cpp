// Column mode of the cpu renderer (runtime/cpu) against the exact double-precision reference,
// the analytic Plummer column density, and itself on one thread. Scenes and metrics are the GL
// tests' (gl/gl_fixture.h); no test here opens a GL context (the comparison with the GL renderer
// at equal settings is in tests/gl/cpu_backend_test.cpp).
#include <gtest/gtest.h>

#include <tbb/global_control.h>

#include <algorithm>
#include <stdexcept>

#include "gl/gl_fixture.h"
#include "runtime/cpu/cpu_renderer.h"
#include "runtime/plummer_column.h"
#include "runtime/reference/reference_renderer.h"

namespace sphstream::test {
namespace {

// LOD off: the same line integral per pixel as the reference, in float, from polynomials in b²
// (column_kernel.h: within 6.4e-7 of f(0)) and the perpendicular distance from float positions
// (~1e-7·z absolute). Measured 7e-7 rel. L2 on a 10⁵-particle sphere at 512² with the float
// table before them; the bound is the GL renderer's.
TEST(CpuColumn, ExactSplattingMatchesReference) {
  for (const auto kernel : {runtime::KernelType::CubicSplineM4, runtime::KernelType::WendlandC2}) {
    runtime::RenderSettings s = column_settings(0.0);
    s.kernel = kernel;
    auto f = prepare(plummer(20000), make_camera(128, 96), s);
    const auto cpu = runtime::cpu::CpuRenderer().render(f->frame());
    const auto ref = runtime::ReferenceRenderer().render(f->frame());
    const ImageDiff d = compare(cpu.image, ref.image);
    EXPECT_LT(d.rel_l2, 1e-5) << runtime::kernel_name(kernel);
    EXPECT_LT(d.max_rel_peak, 1e-4) << runtime::kernel_name(kernel);
    EXPECT_EQ(cpu.stats.backend, "cpu");
    EXPECT_EQ(cpu.stats.extra["splat_levels"], 1);
    EXPECT_GT(cpu.stats.particle_pixel_pairs, 0u);
  }
}

// LOD on (default 16 px): the GL renderer's scheme and bound (tests/gl/column_test.cpp). An
// isolated footprint of s level pixels per radius errs by ε(s) (column_lod_error.cpp: 2.9e-4
// at s = 8, 1.6e-5 at 16; 1.9e-3 at 5, 9.3e-4 at 6), overlapping ones of different levels and
// phases less. Measured on this close-up (rel. L2 / max of peak): 1.8e-6 / 2.0e-6 (16 px) and
// 1.1e-4 / 1.5e-4 (8 px, footprints half as wide); before the levels had margins
// (column_splats.h's level_margin), the border's clamped upsampling made it 2.0e-4 / 4.3e-4 and
// 7.1e-4 / 1.4e-3. Bounds 2e-5 / 4e-5 (about 10 times the measure, below ε(8), far below the
// clamped levels') and 5e-4 / 1e-3 (below ε(6), the error of footprints with s ∈ (4, 8]).
TEST(CpuColumn, LevelOfDetailWithinStatedBound) {
  auto exact = prepare(plummer(20000), make_camera(128, 128, {0, 0, 5}), column_settings(0.0));
  const auto cpu_exact = runtime::cpu::CpuRenderer().render(exact->frame());
  const auto ref = runtime::ReferenceRenderer().render(exact->frame());
  for (const double lod : {16.0, 8.0}) {
    auto f = prepare(plummer(20000), make_camera(128, 128, {0, 0, 5}), column_settings(lod));
    const auto cpu = runtime::cpu::CpuRenderer().render(f->frame());
    ASSERT_GT(cpu.stats.extra["splat_levels"].get<int>(), 2);  // coarse levels are in use
    const ImageDiff d = compare(cpu.image, ref.image);
    std::printf(
        "cpu column, LOD %g px: rel. L2 %.3g, max of peak %.3g, pairs %.3g of exact\n", lod,
        d.rel_l2, d.max_rel_peak,
        double(cpu.stats.particle_pixel_pairs) / double(cpu_exact.stats.particle_pixel_pairs));
    EXPECT_LT(d.rel_l2, lod == 16.0 ? 2e-5 : 5e-4) << lod;
    EXPECT_LT(d.max_rel_peak, lod == 16.0 ? 4e-5 : 1e-3) << lod;
    // The level of detail must actually save (particle, pixel) pairs: 0.597 and 0.253 of them
    // here (0.564 and 0.229 before the levels' margins, which take a large share of a 128²
    // image's coarse levels).
    EXPECT_LT(double(cpu.stats.particle_pixel_pairs),
              (lod == 16.0 ? 0.65 : 0.3) * double(cpu_exact.stats.particle_pixel_pairs));
  }
}

// Partial integrals of supports cut by near and far: the 256×256 g(b, u) table interpolated
// bilinearly as GL does (~3e-5 of f(0) per particle): the GL test's bound.
TEST(CpuColumn, NearAndFarPlanesClipSupports) {
  runtime::Camera cam = make_camera(96, 96, {0, 0, 2.0}, {0, 0, 0}, 60.0);
  cam.z_near = 1.5;
  cam.z_far = 3.0;
  auto f = prepare(plummer(20000), cam, column_settings(0.0));
  const auto cpu = runtime::cpu::CpuRenderer().render(f->frame());
  const auto ref = runtime::ReferenceRenderer().render(f->frame());
  const ImageDiff d = compare(cpu.image, ref.image);
  EXPECT_LT(d.rel_l2, 1e-4);
  EXPECT_LT(d.max_rel_peak, 2e-4);
  EXPECT_GT(cpu.stats.extra["splats_clipped"].get<int>(), 1000);
}

// The eye inside the sphere: supports that contain the eye or cross z = 0 cover the whole image
// (partial integrals from the near plane). With LOD off every pixel is exact (bound as for the
// clipped supports). With the default LOD every support takes the level of its angular radius
// (column_splats.h); beside the eye the perspective stretches a footprint across the image
// (its profile is no longer the round one the bound of the outside views assumes): measured
// 7.8e-4 rel. L2, 5.8e-3 of the peak (bilinear upsampling: 1.25e-3, 7.5e-3; levels following
// the boxes alone: 6.7e-3, 2.5e-2); bounds 2e-3 and 1e-2.
TEST(CpuColumn, CameraInsideTheData) {
  for (const double lod : {0.0, 16.0}) {
    auto f = prepare(plummer(20000), make_camera(96, 96, {0.1, 0.2, 0.3}, {0, 0, 0}, 70.0),
                     column_settings(lod));
    const auto cpu = runtime::cpu::CpuRenderer().render(f->frame());
    const auto ref = runtime::ReferenceRenderer().render(f->frame());
    const ImageDiff d = compare(cpu.image, ref.image);
    std::printf("camera inside, LOD %g: rel. L2 %.3g, max of peak %.3g\n", lod, d.rel_l2,
                d.max_rel_peak);
    EXPECT_LT(d.rel_l2, lod == 0.0 ? 1e-4 : 2e-3) << lod;
    EXPECT_LT(d.max_rel_peak, lod == 0.0 ? 2e-4 : 1e-2) << lod;
  }
}

// Against the analytic column density (plummer_column.h), with the default level of detail:
// its error (<= 1e-3, above) is well inside the Poisson and smoothing tolerance of every ring.
TEST(CpuColumn, PlummerSphereMatchesAnalyticColumnDensity) {
  runtime::cpu::CpuRenderer renderer;
  runtime::RenderSettings s;
  s.mode = runtime::RenderMode::Column;
  runtime::test::expect_plummer_column_density(renderer, s, "cpu");
}

// Screen tiles own their pixels and sum their particles in a fixed order: the image is the same
// bit for bit on one thread as on all.
TEST(CpuColumn, SameImageOnAnyThreadCount) {
  auto f = prepare(plummer(20000), make_camera(160, 120, {0, 0, 5}), column_settings(16.0));
  const auto all = runtime::cpu::CpuRenderer().render(f->frame());
  runtime::RenderResult one;
  {
    tbb::global_control serial(tbb::global_control::max_allowed_parallelism, 1);
    one = runtime::cpu::CpuRenderer().render(f->frame());
  }
  ASSERT_EQ(all.image.pixels.size(), one.image.pixels.size());
  EXPECT_TRUE(
      std::equal(all.image.pixels.begin(), all.image.pixels.end(), one.image.pixels.begin()));
  EXPECT_GT(*std::max_element(all.image.pixels.begin(), all.image.pixels.end()), 0.0f);
}

TEST(CpuColumn, EmptyFrustumGivesBlackImage) {
  auto f =
      prepare(plummer(20000), make_camera(128, 128, {0, 0, 8}, {0, 0, 20}), column_settings(16));
  ASSERT_EQ(f->particles.size(), 0u);
  const auto cpu = runtime::cpu::CpuRenderer().render(f->frame());
  ASSERT_EQ(cpu.image.pixels.size(), 128u * 128u);
  for (float v : cpu.image.pixels) ASSERT_EQ(v, 0.0f);
}

// The volume modes are not the cpu renderer's yet: refused, not drawn wrongly.
TEST(CpuColumn, RefusesTheVolumeModes) {
  runtime::RenderSettings s;
  s.mode = runtime::RenderMode::Dvr;
  auto f = prepare(plummer(2000), make_camera(32, 32), s);
  EXPECT_THROW(runtime::cpu::CpuRenderer().render(f->frame()), std::invalid_argument);
}

// The level-of-detail error estimate (column_lod_error.h) against the true error, the cpu image
// against the exact reference, for both kernels and r_max = 3 and 6. Its tables come from
// isolated footprints, not from these scenes. Measured: 0.94-1.09 of the truth with the sphere
// in view, 1.00-1.23 from close up (Wendland C2 at r_max = 6 highest); on bench/column_cpu.sh's
// spheres 0.98-1.03 (r_max = 5-16). Before the levels had margins (column_splats.h), footprints
// cut by the border had erred more, and more coherently, than the model held: 0.42-0.83 close up
// at r_max = 6, where the true error was 1.4-2.7 times what it is with them.
// Bounds [0.85, 1.35] everywhere.
TEST(CpuColumn, LodErrorEstimateFollowsTheError) {
  const runtime::Camera scenes[] = {make_camera(160, 160, {0.0, 0.0, 14.0}),
                                    make_camera(160, 120, {0.3, 0.2, 5.0}, {0.4, 0.0, 0.0}, 50.0),
                                    make_camera(160, 160, {0.0, 0.0, 2.5}, {0.0, 0.0, 0.0}, 60.0)};
  const formats::ParticleBatch& sphere = plummer(30000);
  for (const runtime::Camera& cam : scenes)
    for (const auto kernel :
         {runtime::KernelType::CubicSplineM4, runtime::KernelType::WendlandC2}) {
      runtime::RenderSettings exact = column_settings(0.0);
      exact.kernel = kernel;
      const auto ref = runtime::ReferenceRenderer().render(prepare(sphere, cam, exact)->frame());
      for (const double r_max : {3.0, 6.0}) {
        runtime::RenderSettings s = exact;
        s.splat_max_radius_px = r_max;
        const auto cpu = runtime::cpu::CpuRenderer().render(prepare(sphere, cam, s)->frame());
        const double measured = compare(cpu.image, ref.image).rel_l2;
        const double estimate = cpu.stats.extra["lod_error_estimate"];
        ASSERT_GT(measured, 1e-5);  // the levels were used: the error is the LOD's, not float's
        std::printf("scene %d %s r_max %g: rel. L2 %.3g, estimate %.3g of it\n", int(&cam - scenes),
                    runtime::kernel_name(kernel), r_max, measured, estimate / measured);
        EXPECT_GE(estimate, 0.85 * measured) << runtime::kernel_name(kernel) << " " << r_max;
        EXPECT_LE(estimate, 1.35 * measured) << runtime::kernel_name(kernel) << " " << r_max;
      }
      // Without coarse levels there is nothing to estimate.
      EXPECT_EQ(runtime::cpu::CpuRenderer()
                    .render(prepare(sphere, cam, exact)->frame())
                    .stats.extra["lod_error_estimate"],
                0.0);
    }
}

}  // namespace
}  // namespace sphstream::test
