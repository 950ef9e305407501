// dvr, iso and mixed of the cpu renderer (runtime/cpu/cpu_volume.h) against the double-precision
// reference on the same adaptive grid (reference_adaptive.cpp), an analytic iso-surface, and
// itself on one thread. The comparison with GL at equal settings is in
// tests/gl/cpu_backend_test.cpp.
#include <gtest/gtest.h>

#include <tbb/global_control.h>

#include <cmath>
#include <numbers>
#include <utility>

#include "gl/gl_fixture.h"
#include "runtime/core/compositing.h"
#include "runtime/core/kernel.h"
#include "runtime/cpu/cpu_renderer.h"
#include "runtime/reference/reference_renderer.h"
#include "runtime/scene_fixture.h"

namespace sphstream::test {
namespace {

// The scenes of tests/gl/adaptive_grid_test.cpp (several brick levels, empty bricks, the particle
// LOD), plus the Wendland kernel with coverage. Both renderers discretise identically; the cpu
// renderer sums in float (about 100 terms a vertex, each rounded to 6e-8 relative), interpolates
// from float lattices and composites in float (ray_packet.h): measured 1.3-1.4e-7 rel. L2 and
// at most 4.8e-7 of the peak in these five cases; the bounds are the GL renderer's, which rounds
// likewise.
TEST(CpuVolume, DvrMatchesAdaptiveReference) {
  struct Case {
    bool normalize;
    int finer;
    runtime::KernelType kernel;
    bool coverage;
  };
  const auto m4 = runtime::KernelType::CubicSplineM4;
  for (const Case c :
       {Case{false, 1, m4, false}, Case{true, 1, m4, false}, Case{false, 0, m4, false},
        Case{false, 2, m4, false}, Case{true, 1, runtime::KernelType::WendlandC2, true}}) {
    runtime::RenderSettings s = adaptive_settings(runtime::RenderMode::Dvr);
    s.field.normalize = c.normalize;
    s.grid_depth_finer = c.finer;
    s.kernel = c.kernel;
    s.coverage = c.coverage;
    auto f = prepare(plummer(20000), make_camera(96, 80, {3.0, 0.3, 8.0}, {3.0, 0.3, 0.0}), s);
    const auto cpu = runtime::cpu::CpuRenderer().render(f->frame());
    const auto ref = runtime::ReferenceRenderer().render(f->frame());
    const ImageDiff d = compare(cpu.image, ref.image);
    const std::string what = "normalize " + std::to_string(c.normalize) + " finer " +
                             std::to_string(c.finer) + " " + runtime::kernel_name(c.kernel);
    EXPECT_LT(d.rel_l2, 1e-5) << what;
    EXPECT_LT(d.max_rel_peak, 1e-4) << what;
    EXPECT_EQ(cpu.stats.backend, "cpu");
    const auto& g = cpu.stats.extra["grid"];
    EXPECT_EQ(g, ref.stats.extra["grid"]) << what;
    EXPECT_GT(g["interpolated_particles"].get<int>(), 0);  // the particle LOD takes part
    EXPECT_GT(g["empty_bricks"].get<int>(), g["bricks"].get<int>() / 20);
    EXPECT_EQ(cpu.stats.slabs_total, ref.stats.slabs_total);
  }
}

// Iso / mixed: a crossing flips where a sample sits within float error of an iso value, so the
// bounds are on the fraction of pixels beyond 1e-2 and the mean (the GL renderer's).
TEST(CpuVolume, IsoAndMixedMatchAdaptiveReference) {
  for (const auto mode : {runtime::RenderMode::Iso, runtime::RenderMode::Mixed}) {
    auto f = prepare(plummer(20000), make_camera(96, 80, {3.0, 0.3, 8.0}, {3.0, 0.3, 0.0}),
                     adaptive_settings(mode));
    const auto cpu = runtime::cpu::CpuRenderer().render(f->frame());
    const auto ref = runtime::ReferenceRenderer().render(f->frame());
    const ImageDiff d = compare(cpu.image, ref.image, 1e-2);
    EXPECT_LT(d.frac_above, 0.01) << runtime::mode_name(mode);
    EXPECT_LT(d.mean_abs, 1e-3) << runtime::mode_name(mode);
    int opaque = 0;
    for (int j = 0; j < ref.image.height; ++j)
      for (int i = 0; i < ref.image.width; ++i) opaque += ref.image.at(i, j, 3) > 0.5;
    EXPECT_GT(opaque, ref.image.width * ref.image.height / 20) << runtime::mode_name(mode);
  }
}

// Each brick sums its particles in list order and each ray is one task's, so the image does not
// depend on the number of threads, bit for bit.
TEST(CpuVolume, OneThreadGivesTheSameImage) {
  auto f = prepare(plummer(20000), make_camera(96, 80, {3.0, 0.3, 8.0}, {3.0, 0.3, 0.0}),
                   adaptive_settings(runtime::RenderMode::Mixed));
  const auto many = runtime::cpu::CpuRenderer().render(f->frame());
  tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
  const auto single = runtime::cpu::CpuRenderer().render(f->frame());
  ASSERT_EQ(many.image.pixels.size(), single.image.pixels.size());
  EXPECT_EQ(many.image.pixels, single.image.pixels);
}

// One M4 particle, h = 1, at depth 10 on the central ray of a 65² image, iso value W(1.2): the
// iso-surface is the sphere r = 1.2 (as the reference's SingleParticleIso). With lattice cells
// of at most 0.05 h the adaptive grid is at level 0 (every vertex), and with the particle LOD
// off its field is exact at the vertices, so the reference's analytic bounds apply: pixel rays
// clear of the sampling band inside the silhouette are opaque, none outside it is hit, the disc's
// radius is the analytic one within 0.5 px, and the central pixel is shaded facing the light.
TEST(CpuVolume, SingleParticleIsoSurfaceHasTheAnalyticSilhouette) {
  using namespace runtime;
  using runtime::test::add_particle;
  using runtime::test::axis_camera;
  constexpr int kSize = 65;
  constexpr double kTan = 0.25, kZ0 = 10.0, kRiso = 1.2;
  const ViewTransform view(axis_camera(kSize, kSize, kTan));
  ViewParticles p;
  add_particle(p, 0.0, 0.0, kZ0, 1.0, 1.0);
  const DepthRange depth = fit_depth_range(p);
  RenderSettings s;
  s.mode = RenderMode::Iso;
  s.grid = GridKind::Adaptive;
  s.grid_cell_factor = 0.05;
  s.resample_max_radius_cells = 0.0;
  s.tf = "gray";
  s.range_min = 0.0;
  s.range_max = 0.1;
  s.iso_values = {kernel_W(KernelType::CubicSplineM4, kRiso, 1.0)};
  s = resolve_settings(s, p, depth);
  const RenderResult res = cpu::CpuRenderer().render({view, p, depth, s});
  ASSERT_EQ(res.image.channels, 4);
  EXPECT_EQ(res.stats.extra["grid"]["bricks_per_level"][0].get<int>(),
            res.stats.extra["grid"]["bricks"].get<int>() -
                res.stats.extra["grid"]["empty_bricks"].get<int>());
  const PerspectiveGrid grid(view, depth.z_near, depth.z_far);
  const double ds = grid.kappa() * kZ0 * 1.05;
  const double band = 2.0 * (ds / 2) * (ds / 2) / 2.0 / kRiso;  // reference_volume_test.cpp
  runtime::test::expect_iso_silhouette(res.image, view, kZ0, kRiso, band, kTan);
  EXPECT_NEAR(res.image.at(kSize / 2, kSize / 2, 0),
              s.iso_values[0] / 0.1 * (kAmbient + kDiffuse) + kSpecular, 1e-5);
}

// The full grid is the GL renderer's and the reference's: the cpu renderer says so.
TEST(CpuVolume, RefusesTheFullGrid) {
  runtime::RenderSettings s = adaptive_settings(runtime::RenderMode::Dvr);
  s.grid = runtime::GridKind::Full;
  auto f = prepare(plummer(2000), make_camera(32, 32), s);
  EXPECT_THROW(runtime::cpu::CpuRenderer().render(f->frame()), std::invalid_argument);
}

}  // namespace
}  // namespace sphstream::test
