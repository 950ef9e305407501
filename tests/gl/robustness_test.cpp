// Stiff cases of DESIGN.md for the GL renderer: many particles in one cell, far/near = 1e6,
// a huge support around the camera. Each is held against an exact answer or the reference.
#include <gtest/gtest.h>

#include <cmath>

#include "gl/gl_fixture.h"
#include "runtime/reference/reference_renderer.h"

namespace sphstream::test {
namespace {

// n identical particles at one point (all in one grid cell): the float atomic sums must not lose
// mass, and the Shepard-normalised field must be exactly the particles' common value wherever
// the kernel is non-zero. Column: Σ q F is n times one particle's integral.
formats::ParticleBatch one_cell(std::size_t n) {
  formats::ParticleBatch b;
  b.x.assign(n, 0.01);
  b.y.assign(n, -0.02);
  b.z.assign(n, 0.0);
  b.h.assign(n, 0.05);
  b.mass.assign(n, 1.0 / double(n));
  b.density.assign(n, 3.0);
  return b;
}

TEST(Robustness, ManyParticlesInOneCell) {
  const formats::ParticleBatch b = one_cell(100000);
  runtime::RenderSettings s;
  s.mode = runtime::RenderMode::Column;
  s.splat_max_radius_px = 0;
  auto f = prepare(b, make_camera(64, 64, {0, 0, 4}), s);
  const auto gl = gl_renderer().render(f->frame());
  const auto ref = runtime::ReferenceRenderer().render(f->frame());
  const ImageDiff d = compare(gl.image, ref.image);
  // 1e5 float additions of near-equal terms per pixel by blending: relative ~1e5·6e-8/2 = 3e-3
  // worst case (sequential summation bias), typically far less.
  EXPECT_LT(d.rel_l2, 3e-3);

  // Normalised density: num/den = Σ m W / Σ (m/ρ) W = ρ = 3 exactly for identical particles.
  s.mode = runtime::RenderMode::Dvr;
  s.field.normalize = true;
  auto g = prepare(b, make_camera(64, 64, {0, 0, 4}), s);
  const runtime::PerspectiveGrid grid(g->view, g->depth.z_near, g->depth.z_far);
  const int k = int(grid.slice_of_depth(4.0));
  const runtime::GridSamples gs = gl_renderer().resample(g->frame(), grid, k, k + 1);
  int inside = 0;
  for (std::size_t v = 0; v < gs.numerator.size(); ++v) {
    if (!(gs.denominator[v] > 0)) continue;
    ++inside;
    // Each float sum of n terms (atomic adds, arbitrary order) is within n·u (u = 2^-24) of the
    // exact one, so the ratio is within 2n·u = 1.2e-2 relative (measured: up to 5.6e-3 here).
    EXPECT_NEAR(gs.numerator[v] / gs.denominator[v], 3.0, 3.0 * 2.0 * 1e5 * 0x1p-24) << v;
  }
  EXPECT_GT(inside, 4);
}

// far/near = 1e6: ~1e3 slices at 64 rows; the rays see the whole sphere.
TEST(Robustness, FarOverNearOfAMillion) {
  runtime::Camera cam = make_camera(48, 48, {0, 0, 8});
  cam.z_near = 1.2e-5;
  cam.z_far = 12.0;
  runtime::RenderSettings s;
  s.mode = runtime::RenderMode::Dvr;
  s.log_scale = true;
  s.resample_max_radius_cells = 0.0;  // exact resampling (the level of detail: lod_test.cpp)
  auto f = prepare(plummer(5000), cam, s);
  const auto gl = gl_renderer().render(f->frame());
  ASSERT_GT(gl.stats.grid_slices, 800);
  const auto ref = runtime::ReferenceRenderer().render(f->frame());
  const ImageDiff d = compare(gl.image, ref.image);
  EXPECT_LT(d.rel_l2, 1e-4);  // as in VolumeModes.DvrMatchesReference
  EXPECT_LT(d.max_rel_peak, 5e-4);
}

}  // namespace
}  // namespace sphstream::test
