// A camera inside the data (DESIGN.md, stiff cases): supports surround the eye, the fitted near
// plane falls to far·1e-6, and a purely geometric perspective grid would spend ln(10⁶)/ln ρ
// slices on it. With the evenly spaced zone near the eye (perspective_grid.h, z_uniform from
// fit_depth_range) the GL renderer still matches the CPU reference at the same discretisation,
// the image stays that of the fine geometric grid, and it takes a fraction of the slices.
#include <gtest/gtest.h>

#include <cstdio>

#include "gl_fixture.h"
#include "runtime/reference/reference_renderer.h"

namespace sphstream::test {
namespace {

struct InsideFrame {
  runtime::ViewTransform view{make_camera(96, 96, {0.0, 0.0, 0.7}, {0.0, 0.0, -1.0}, 60.0)};
  runtime::ViewParticles particles;
  runtime::DepthRange depth;
  runtime::RenderSettings settings;
};

InsideFrame inside(bool uniform_zone) {
  InsideFrame f;
  f.settings.mode = runtime::RenderMode::Dvr;
  f.settings.log_scale = true;
  f.settings.resample_max_radius_cells = 0.0;  // exact resampling: only the grid differs
  f.particles = runtime::make_view_particles(plummer(20000, 5, 4.0), f.view, f.settings.field, "p");
  const double kappa = f.view.pixel_angle();
  f.depth = runtime::fit_depth_range(f.particles, 1e-6, uniform_zone ? kappa : 0.0);
  f.settings = runtime::resolve_settings(f.settings, f.particles, f.depth);
  return f;
}

TEST(CameraInside, EvenlySpacedZoneMatchesReferenceAndTheFineGrid) {
  const InsideFrame a = inside(true);
  ASSERT_GT(a.depth.z_uniform, a.depth.z_near);
  const runtime::Frame fa{a.view, a.particles, a.depth, a.settings};
  const runtime::RenderResult gl = gl_renderer().render(fa);
  const runtime::RenderResult ref = runtime::ReferenceRenderer().render(fa);
  const double vs_ref = compare(gl.image, ref.image).rel_l2;

  // The same frame on the purely geometric grid (the range's defaults resolved identically).
  InsideFrame b = inside(false);
  b.settings = a.settings;
  const runtime::RenderResult fine =
      gl_renderer().render({b.view, b.particles, b.depth, b.settings});
  const double vs_fine = compare(gl.image, fine.image).rel_l2;
  std::printf("camera inside: %d slices (geometric %d), gl vs reference %.3g, vs geometric %.3g\n",
              gl.stats.grid_slices, fine.stats.grid_slices, vs_ref, vs_fine);
  EXPECT_LT(vs_ref, 1e-4);  // as the other dvr comparisons (1.7e-6 measured there)
  // Slices δ = h_min/4 apart put >= 16 samples across every support in the zone; what differs
  // is the compositing over those longer segments, O((δ/h)²) of the near zone's share of the
  // image: measured 1e-4.
  EXPECT_LT(vs_fine, 1e-3);
  EXPECT_LT(3 * gl.stats.grid_slices, fine.stats.grid_slices);
}

}  // namespace
}  // namespace sphstream::test
