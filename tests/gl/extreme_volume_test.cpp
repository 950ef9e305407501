// Extreme inputs in the volume modes on the adaptive grid, on all three renderers (gl, cpu, and
// the double reference on the same grid): coordinates far from the origin against the same scene
// at the origin, and smoothing lengths and depths over many decades against the reference.
#include <gtest/gtest.h>

#include <cstdio>
#include <vector>

#include "gl_fixture.h"
#include "runtime/cpu/cpu_renderer.h"
#include "runtime/reference/reference_renderer.h"

namespace sphstream::test {
namespace {

// A Plummer sphere and its camera moved 10⁹ from the origin: view space is formed in double, so
// each renderer must draw what it draws at the origin (positions keep 1e9·2^-52 ≈ 2e-7 absolute,
// 1e-5 of the smallest h here; the brick levels and lists, made in double from view space, come
// out the same). dvr to the float renderers' accuracy, bound 1e-5 rel. L2 (measured ~1e-7);
// mixed may flip a pixel where a sample lies within rounding of an iso value: at most 0.5% of
// the pixels beyond 1e-2.
TEST(ExtremeVolume, CoordinatesOffsetByABillion) {
  const formats::ParticleBatch& near = plummer(5000);
  formats::ParticleBatch far = near;
  const double offset = 1e9;
  for (std::size_t n = 0; n < far.size(); ++n) {
    far.x[n] += offset;
    far.y[n] -= offset;
    far.z[n] += 0.5 * offset;
  }
  const glm::dvec3 shift(offset, -offset, 0.5 * offset);
  const runtime::Camera a = make_camera(64, 64, {0.5, 0.3, 6}, {0, 0, 0});
  const runtime::Camera b = make_camera(64, 64, a.eye + shift, a.look_at + shift);
  for (const auto mode : {runtime::RenderMode::Dvr, runtime::RenderMode::Mixed}) {
    auto fa = prepare(near, a, adaptive_settings(mode));
    auto fb = prepare(far, b, adaptive_settings(mode));
    const auto ra = render_all(*fa), rb = render_all(*fb);
    for (std::size_t k = 0; k < ra.size(); ++k) {
      const ImageDiff d = compare(rb[k].image, ra[k].image, 1e-2);
      std::printf("offset 1e9, %s, %s: rel. L2 %.3g against the scene at the origin\n",
                  runtime::mode_name(mode), ra[k].name, d.rel_l2);
      if (mode == runtime::RenderMode::Dvr)
        EXPECT_LT(d.rel_l2, 1e-5) << ra[k].name;
      else
        EXPECT_LT(d.frac_above, 0.005) << ra[k].name;
    }
  }
}

// Smoothing lengths spanning 10⁶ in one view (a cloud of small particles inside a huge one that
// contains the eye, another huge one far behind, a tiny one just in front of the eye) and depths
// spanning 10⁸ (near 10⁻³, far 10⁵): gl and cpu against the double reference on the same adaptive
// grid, dvr at the float bound of the adaptive-grid tests (1e-4 rel. L2). The auto absorption
// leaves this view faint (opacity ~1e-4 at most), which is what found GL's opacity 3% off while
// it kept T and took 1 − T at the end (compositing.glsl).
TEST(ExtremeVolume, SmoothingLengthsAndDepthsOverManyDecades) {
  formats::ParticleBatch b;
  const formats::ParticleBatch& cloud = plummer(3000);
  auto add = [&](double x, double y, double z, double h, double m) {
    b.x.push_back(x);
    b.y.push_back(y);
    b.z.push_back(z);
    b.h.push_back(h);
    b.mass.push_back(m);
  };
  for (std::size_t n = 0; n < cloud.size(); ++n)  // h ~ 1e-2 … 1e-1
    add(cloud.x[n], cloud.y[n], cloud.z[n], cloud.h[n], cloud.mass[n]);
  add(0.0, 0.0, 0.0, 1e4, 1e6);     // a huge particle containing eye and cloud
  add(3.0, 2.0, -4.0e4, 2e3, 1e5);  // another far behind, 4e4 away
  add(0.2, 0.1, 5.9, 2e-3, 1e-6);   // a tiny one just in front of the eye
  runtime::Camera cam = make_camera(64, 64, {0, 0, 6}, {0, 0, 0}, 50.0);
  cam.z_near = 1e-3;
  cam.z_far = 1e5;
  auto f = prepare(b, cam, adaptive_settings(runtime::RenderMode::Dvr));
  const auto r = render_all(*f);
  for (int k = 0; k < 2; ++k) {
    const ImageDiff d = compare(r[k].image, r[2].image);
    std::printf("h over 1e6, depths over 1e8, dvr, %s: rel. L2 %.3g, max of peak %.3g\n", r[k].name,
                d.rel_l2, d.max_rel_peak);
    EXPECT_LT(d.rel_l2, 1e-4) << r[k].name;
  }
}

}  // namespace
}  // namespace sphstream::test
