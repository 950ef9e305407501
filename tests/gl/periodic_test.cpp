// The GL renderer on a periodic box (runtime/core/periodic.h) against the CPU reference: the
// column mode's box-clipped partial line integrals and the volume modes' vertex mask, on a
// clustered (Plummer) scene wrapped into a unit box, seen from a corner so that rays enter and
// leave through several faces.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "gl_fixture.h"
#include "runtime/core/periodic.h"
#include "runtime/cpu/cpu_renderer.h"
#include "runtime/reference/reference_renderer.h"

namespace sphstream::test {
namespace {

struct PeriodicScene {
  formats::ParticleBatch wrapped, images;
  runtime::PeriodicBox box;
};

// 20k Plummer particles (a = 0.15) centred at (0.9, 0.5, 0.1), wrapped into [0, 1)³: the
// sphere straddles the faces x = 1 and z = 0.
const PeriodicScene& scene() {
  static const PeriodicScene s = [] {
    PeriodicScene p;
    p.wrapped = plummer(20000, 3, 4.0);
    for (std::size_t i = 0; i < p.wrapped.size(); ++i) {
      auto wrap = [](double v) { return v - std::floor(v); };
      p.wrapped.x[i] = wrap(0.9 + 0.15 * p.wrapped.x[i]);
      p.wrapped.y[i] = wrap(0.5 + 0.15 * p.wrapped.y[i]);
      p.wrapped.z[i] = wrap(0.1 + 0.15 * p.wrapped.z[i]);
      p.wrapped.h[i] = std::min(0.15 * p.wrapped.h[i], 0.2);
    }
    p.box.size = 1.0;
    const formats::ParticleBatch* one = &p.wrapped;
    p.images = runtime::periodic_images({&one, 1}, p.box);
    return p;
  }();
  return s;
}

// The box's particles and their periodic images, clipped to the box, as the program prepares
// them (runtime::prepare_frame).
runtime::PreparedFrame prepare_periodic(const runtime::ViewTransform& view,
                                        const runtime::RenderSettings& s) {
  const PeriodicScene& p = scene();
  const formats::ParticleBatch* parts[2] = {&p.wrapped, &p.images};
  return runtime::prepare_frame({view, s, 0.0, 0.0, "periodic"},
                                std::span<const formats::ParticleBatch* const>(parts, 2), p.box);
}

runtime::Image render_both(const runtime::RenderSettings& settings, runtime::Image* reference) {
  const runtime::ViewTransform view(make_camera(96, 96, {2.2, 1.7, 2.6}, {0.5, 0.5, 0.5}, 40.0));
  const runtime::PreparedFrame f = prepare_periodic(view, settings);
  *reference = runtime::ReferenceRenderer().render(f.frame()).image;
  return gl_renderer().render(f.frame()).image;
}

TEST(GlPeriodic, ColumnMatchesReferenceWithBoxClipping) {
  runtime::RenderSettings s;
  s.mode = runtime::RenderMode::Column;
  s.splat_max_radius_px = 0.0;  // exact, as the reference
  runtime::Image ref;
  const runtime::Image gl = render_both(s, &ref);
  const ImageDiff d = compare(gl, ref);
  std::printf("periodic column: gl vs reference rel. L2 %.3g\n", d.rel_l2);
  // Same line integrals in float: ~1e-6 per pixel (the unclipped column test measures 5e-7).
  EXPECT_LT(d.rel_l2, 1e-5);
}

// The cpu renderer's box clipping (its CLIPPED path, as splat_column.frag's) on the same scene.
TEST(GlPeriodic, CpuColumnMatchesReferenceWithBoxClipping) {
  runtime::RenderSettings s;
  s.mode = runtime::RenderMode::Column;
  s.splat_max_radius_px = 0.0;
  const runtime::ViewTransform view(make_camera(96, 96, {2.2, 1.7, 2.6}, {0.5, 0.5, 0.5}, 40.0));
  const runtime::PreparedFrame f = prepare_periodic(view, s);
  const runtime::RenderResult cpu = runtime::cpu::CpuRenderer().render(f.frame());
  const ImageDiff d = compare(cpu.image, runtime::ReferenceRenderer().render(f.frame()).image);
  std::printf("periodic column: cpu vs reference rel. L2 %.3g\n", d.rel_l2);
  EXPECT_LT(d.rel_l2, 1e-5);
  EXPECT_GT(cpu.stats.extra["splats_clipped"].get<int>(), 100);
}

TEST(GlPeriodic, DvrMatchesReferenceWithTheVertexMask) {
  runtime::RenderSettings s;
  s.mode = runtime::RenderMode::Dvr;
  s.log_scale = true;
  s.resample_max_radius_cells = 0.0;  // exact, as the reference
  runtime::Image ref;
  const runtime::Image gl = render_both(s, &ref);
  std::printf("periodic dvr: gl vs reference rel. L2 %.3g\n", compare(gl, ref).rel_l2);
  // As the unclipped dvr comparison (measured 1.7e-6): the mask is the same vertex test.
  EXPECT_LT(compare(gl, ref).rel_l2, 1e-4);
}

}  // namespace
}  // namespace sphstream::test
