// The cpu renderer (runtime/cpu) against the GL renderer at equal settings. Column: both evaluate
// the line integral at the same pixel-centre rays with the same 2D level of detail
// (column_splats.h), GL from its float table, the cpu from polynomials in b² fitted to the same
// integrals (column_kernel.h: within 6.4e-7 of f(0)), so they differ by that and float rounding
// (the order of additions, the GL sampler's interpolation weights): measured 1.3e-7 to 2.4e-7
// rel. L2 on 2·10⁴ particles at 128².
#include <gtest/gtest.h>

#include <cstdio>

#include "gl_fixture.h"
#include "runtime/cpu/cpu_renderer.h"

namespace sphstream::test {
namespace {

TEST(CpuBackend, ColumnMatchesGlAtEqualSettings) {
  struct Case {
    glm::dvec3 eye;
    double lod;
  };
  for (const Case c : {Case{{0, 0, 8}, 0.0}, Case{{0, 0, 5}, 16.0}, Case{{0, 0, 5}, 8.0},
                       Case{{0.1, 0.2, 0.3}, 16.0}}) {  // the last from inside the sphere
    runtime::RenderSettings s;
    s.mode = runtime::RenderMode::Column;
    s.splat_max_radius_px = c.lod;
    auto f = prepare(plummer(20000), make_camera(128, 128, c.eye, {0, 0, 0}, 60.0), s);
    const auto gl = gl_renderer().render(f->frame());
    const auto cpu = runtime::cpu::CpuRenderer().render(f->frame());
    EXPECT_EQ(gl.stats.particle_pixel_pairs, cpu.stats.particle_pixel_pairs);
    EXPECT_EQ(gl.stats.extra["splat_levels"], cpu.stats.extra["splat_levels"]);
    // The same preparation's LOD error estimate, over images equal to 1e-5.
    const double gl_estimate = gl.stats.extra["lod_error_estimate"];
    const double cpu_estimate = cpu.stats.extra["lod_error_estimate"];
    EXPECT_NEAR(gl_estimate, cpu_estimate, 1e-4 * cpu_estimate) << c.lod;
    EXPECT_EQ(cpu_estimate > 0.0, c.lod > 0.0) << c.lod;
    const ImageDiff d = compare(cpu.image, gl.image);
    std::printf("cpu vs gl, eye z %.1f, LOD %g: rel. L2 %.3g\n", c.eye.z, c.lod, d.rel_l2);
    EXPECT_LT(d.rel_l2, 1e-5) << c.lod;
    EXPECT_LT(d.max_rel_peak, 1e-5) << c.lod;
  }
}

// Volume modes on the adaptive grid: the same bricks, lattices and marching in float on both
// (cpu_bricks.h, brick_renderer.h), so dvr differs by rounding (the order of additions, GL's
// atomics); the bounds are those both meet against the double reference (adaptive_grid_test).
// Iso and mixed flip a pixel where a sample lies within rounding of an iso value.
TEST(CpuBackend, VolumeModesMatchGlAtEqualSettings) {
  for (const auto mode :
       {runtime::RenderMode::Dvr, runtime::RenderMode::Iso, runtime::RenderMode::Mixed}) {
    runtime::RenderSettings s;
    s.mode = mode;
    s.grid = runtime::GridKind::Adaptive;
    s.iso_values = {0.02, 0.2};
    s.iso_opacity = 0.6;
    s.log_scale = true;
    auto f = prepare(plummer(20000), make_camera(96, 80, {2.0, 0.3, 7.0}, {2.0, 0.3, 0.0}), s);
    const auto gl = gl_renderer().render(f->frame());
    const auto cpu = runtime::cpu::CpuRenderer().render(f->frame());
    EXPECT_EQ(gl.stats.extra["grid"], cpu.stats.extra["grid"]);
    const ImageDiff d = compare(cpu.image, gl.image, 1e-2);
    std::printf("cpu vs gl, %s: rel. L2 %.3g, %.3g of pixels beyond 1e-2\n",
                runtime::mode_name(mode), d.rel_l2, d.frac_above);
    if (mode == runtime::RenderMode::Dvr) {
      EXPECT_LT(d.rel_l2, 1e-4);
      EXPECT_LT(d.max_rel_peak, 5e-4);
    } else {
      EXPECT_LT(d.frac_above, 0.01) << runtime::mode_name(mode);
      EXPECT_LT(d.mean_abs, 1e-3) << runtime::mode_name(mode);
    }
  }
}

}  // namespace
}  // namespace sphstream::test
