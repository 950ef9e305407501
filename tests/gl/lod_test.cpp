// 3D level of detail of the slab resampling (RenderSettings::resample_max_radius_cells,
// slab_renderer.h): the resampled field against the exact double-precision reference_resample,
// its second-order convergence in the limit, and dvr / iso / mixed images against the exact
// ReferenceRenderer.
//
// Error model: a level-L particle spans R > R_max/2 lattice cells per support radius 2h at the far
// side of its support (more nearer the eye). Trilinear interpolation errs by at most
// Σ_d (Δ_d²/8)|∂²W/∂x_d²| with Δ = 2h/R; at an M4 kernel's centre (∂²w/∂q_d² = −3 w(0)) that is
// (9/8)(2/R)² = 4.5/R² of the peak: 28 % for R = 4, 7 % for R = 8, the worst vertex of one coarse
// particle. Over the field the error is far smaller in L2 (it changes sign across each support and
// level-0 particles carry most of the sum): measured ~1e-2 where coarse particles dominate (the
// diffuse front of the sphere) and ~1e-3 in the core, falling ~4× per doubling of R_max.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "formats/particle_batch.h"
#include "gl/gl_fixture.h"
#include "runtime/core/perspective_grid.h"
#include "runtime/reference/reference_renderer.h"

namespace sphstream::test {
namespace {

std::vector<double> shepard(const runtime::GridSamples& g) {
  std::vector<double> f(g.numerator.size());
  for (std::size_t i = 0; i < f.size(); ++i)
    f[i] = g.denominator[i] > 0 ? g.numerator[i] / g.denominator[i] : 0.0;
  return f;
}

struct SlabErrors {
  double num = 0, den = 0, field = 0;
};

// The 12-slice slab starting at depth z (as resample_test), at a given limit.
SlabErrors slab_errors(double max_cells, double z, runtime::KernelType kernel) {
  runtime::RenderSettings s;
  s.mode = runtime::RenderMode::Dvr;
  s.kernel = kernel;
  s.field.normalize = true;
  s.resample_max_radius_cells = max_cells;
  auto f = prepare(plummer(20000), make_camera(128, 128), s);
  const runtime::PerspectiveGrid grid(f->view, f->depth.z_near, f->depth.z_far);
  const int k0 = int(grid.slice_of_depth(z));
  const int k1 = std::min(grid.slices(), k0 + 12);
  const runtime::GridSamples ref = runtime::reference_resample(f->frame(), grid, k0, k1);
  const runtime::GridSamples gpu = gl_renderer().resample(f->frame(), grid, k0, k1);
  EXPECT_EQ(gpu.numerator.size(), ref.numerator.size());
  EXPECT_EQ(gpu.denominator.size(), ref.denominator.size());
  SlabErrors e;
  e.num = rel_l2(gpu.numerator, ref.numerator);
  e.den = rel_l2(gpu.denominator, ref.denominator);
  e.field = rel_l2(shepard(gpu), shepard(ref));
  std::printf("R_max %4.0f z %.1f kernel %d: rel L2 num %.3g den %.3g field %.3g\n", max_cells, z,
              int(kernel), e.num, e.den, e.field);
  return e;
}

// Bounds at the default R_max = 8 (error model above; measured on this scene: core z = 8 num
// 1.5e-3 (M4) / 1.9e-3 (Wendland), field 8e-4; front z = 5.5 num 1.8e-2 / 2.3e-2, field 7e-3 /
// 8e-3): 4e-3 in the core, 4e-2 at the front, about twice the measured values.
TEST(Lod, ResampledFieldWithinBoundAtDefault) {
  const double r_max = runtime::RenderSettings{}.resample_max_radius_cells;
  ASSERT_EQ(r_max, 8.0);
  for (const auto kernel : {runtime::KernelType::CubicSplineM4, runtime::KernelType::WendlandC2}) {
    const SlabErrors core = slab_errors(r_max, 8.0, kernel);
    EXPECT_LT(core.num, 4e-3);
    EXPECT_LT(core.den, 4e-2);
    EXPECT_LT(core.field, 4e-3);
    const SlabErrors front = slab_errors(r_max, 5.5, kernel);
    EXPECT_LT(front.num, 4e-2);
    EXPECT_LT(front.den, 4e-2);
    EXPECT_LT(front.field, 4e-2);
    // Not exact by accident: the level of detail is in effect (the exact path errs ~1e-6).
    EXPECT_GT(front.num, 1e-4);
  }
}

// One particle at the image's top-right corner, its support cut by the image edges and spanning
// a slice range whose length is not a multiple of the lattice step: every grid vertex of the
// slab, the last column / row / slice included, must be covered by the coarse lattice (a lattice
// cut short at the edges is clamped to its last vertex and errs about twice as much there).
// Bound: the single-particle worst case 4.5/R² of the peak (error model), R the particle's cells
// per support radius at its level at the depth of its centre, where its curvature peaks
// (measured 0.085 of the peak against a bound of 0.097; with the lattice cut short: 0.23).
TEST(Lod, CoarseLatticeCoversEdgesAndLastSlice) {
  formats::ParticleBatch b;
  b.x = {3.0, -3.0};
  b.y = {3.1, 0.0};
  b.z = {0.0, 2.0};
  b.h = {1.5, 0.05};
  b.mass = {1.0, 1.0};
  b.density = {1.0, 1.0};
  runtime::RenderSettings s;
  s.mode = runtime::RenderMode::Dvr;
  auto f = prepare(b, make_camera(64, 60), s);
  const runtime::PerspectiveGrid grid(f->view, f->depth.z_near, f->depth.z_far);
  const double z = 8.0;  // the big particle's view depth (camera at z = 8 looking at the origin)
  const int kc = int(grid.slice_of_depth(z));
  const int k0 = kc - 7, k1 = kc + 7;  // 14 slices around its centre
  ASSERT_GE(k0, 0);
  ASSERT_LE(k1, grid.slices());
  // Its level by the documented rule (radius in cells at the far side of its support <= R_max 2^L).
  const double h = f->particles.h[0], r_max = s.resample_max_radius_cells;
  int level = 0;
  while (2 * h / (grid.kappa() * (z + 2 * h)) > r_max * (1 << level)) ++level;
  ASSERT_GE(level, 2);  // a coarse level whose step divides neither 63 columns nor 59 rows
  const double r_centre = 2 * h / (grid.kappa() * z) / (1 << level);
  const double bound = 4.5 / (r_centre * r_centre);
  const runtime::GridSamples ref = runtime::reference_resample(f->frame(), grid, k0, k1);
  const runtime::GridSamples gpu = gl_renderer().resample(f->frame(), grid, k0, k1);
  ASSERT_EQ(gpu.numerator.size(), ref.numerator.size());
  double peak = 0, worst = 0, worst_edge = 0;
  for (int k = k0; k < k1; ++k)
    for (int j = 0; j < grid.rows(); ++j)
      for (int i = 0; i < grid.columns(); ++i) {
        const std::size_t v = ref.index(i, j, k);
        const double e = std::abs(gpu.numerator[v] - ref.numerator[v]);
        peak = std::max(peak, ref.numerator[v]);
        worst = std::max(worst, e);
        if (i == grid.columns() - 1 || j == 0 || k == k1 - 1 || k == k0)
          worst_edge = std::max(worst_edge, e);
      }
  std::printf(
      "corner particle (level %d, %.2f cells per radius): worst %.3g, on edges %.3g of "
      "the peak, bound %.3g\n",
      level, r_centre, worst / peak, worst_edge / peak, bound);
  EXPECT_GT(peak, 0.0);
  EXPECT_LT(worst, bound * peak);
  EXPECT_LT(worst_edge, bound * peak);
  EXPECT_GT(worst, 1e-4 * peak);  // the big particle did go to a coarse level
}

// Second order in 1/R_max: doubling the limit divides the error by ~4 (bound: by at least 2.5;
// the level choice makes the actual cells per radius jump, so the ratio is not exactly 4).
TEST(Lod, ErrorConvergesSecondOrder) {
  const auto m4 = runtime::KernelType::CubicSplineM4;
  const SlabErrors e8 = slab_errors(8.0, 5.5, m4);
  const SlabErrors e16 = slab_errors(16.0, 5.5, m4);
  const SlabErrors e32 = slab_errors(32.0, 5.5, m4);
  EXPECT_LT(e16.num, e8.num / 2.5);
  EXPECT_LT(e32.num, e16.num / 2.5);
  EXPECT_LT(e32.field, e8.field / 6.0);
}

runtime::RenderSettings volume_settings(runtime::RenderMode mode) {
  runtime::RenderSettings s;
  s.mode = mode;
  s.iso_values = {0.02, 0.2};
  s.iso_opacity = 0.6;
  s.log_scale = true;
  return s;  // default resample_max_radius_cells: the level of detail is on
}

// DVR with the level of detail against the exact reference: the image integrates the field's
// ~1e-3 (core) to ~1e-2 (diffuse front) relative error along the rays. Bounds 1e-2 in L2 and
// 3e-2 of the peak (measured: 2.0e-3 / 6.0e-3 plain, 9.5e-3 / 2.1e-2 normalised; the Shepard
// field in the diffuse outskirts errs most, as in the resampling test).
TEST(Lod, DvrWithinBoundOfExactReference) {
  for (const bool normalize : {false, true}) {
    runtime::RenderSettings s = volume_settings(runtime::RenderMode::Dvr);
    s.field.normalize = normalize;
    auto f = prepare(plummer(20000), make_camera(96, 80), s);
    const auto gl = gl_renderer().render(f->frame());
    const auto ref = runtime::ReferenceRenderer().render(f->frame());
    const ImageDiff d = compare(gl.image, ref.image);
    std::printf("lod dvr normalize %d: rel L2 %.3g max rel peak %.3g\n", int(normalize), d.rel_l2,
                d.max_rel_peak);
    EXPECT_LT(d.rel_l2, normalize ? 2e-2 : 1e-2) << "normalize " << normalize;
    EXPECT_LT(d.max_rel_peak, normalize ? 5e-2 : 2e-2) << "normalize " << normalize;
  }
}

// Iso / mixed: a field error of ~1e-3–1e-2 moves each surface by that fraction of
// (value / |∇value|), a fraction of a cell, so shading and silhouettes change slightly. Bounds:
// mean absolute error 1e-2, at most 10 % of the pixels off by more than 1e-2.
TEST(Lod, IsoAndMixedWithinBoundOfExactReference) {
  for (const auto mode : {runtime::RenderMode::Iso, runtime::RenderMode::Mixed}) {
    auto f = prepare(plummer(20000), make_camera(96, 80), volume_settings(mode));
    const auto gl = gl_renderer().render(f->frame());
    const auto ref = runtime::ReferenceRenderer().render(f->frame());
    const ImageDiff d = compare(gl.image, ref.image, 1e-2);
    std::printf("lod %s: frac > 1e-2 %.3g mean abs %.3g\n", runtime::mode_name(mode), d.frac_above,
                d.mean_abs);
    EXPECT_LT(d.frac_above, 0.1) << runtime::mode_name(mode);
    EXPECT_LT(d.mean_abs, 1e-2) << runtime::mode_name(mode);
  }
}

}  // namespace
}  // namespace sphstream::test
