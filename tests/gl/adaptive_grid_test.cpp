// The data-adaptive grid on the GPU (brick_renderer.h) against its double-precision reference
// (reference_adaptive.cpp) at the same discretisation, and its error against the full grid.
#include <gtest/gtest.h>

#include "generate/dam_break.h"
#include "gl/gl_fixture.h"
#include "runtime/reference/reference_renderer.h"

namespace sphstream::test {
namespace {

// The sphere fills the left of this view: its bricks take several levels and a good part of
// them are empty (asserted), so every kind of seam and the skipping are exercised. Bounds as for
// the full grid (volume_modes_test: float resampling and compositing, ~1e-6 measured).
// The depth lattices finer than the columns by 1 (the default), 0 and 2 levels: the particle LOD
// lattices (isotropic) reach brick lattices 1, 2, 4 or 8 times finer in depth (lod_upsample.comp).
TEST(AdaptiveGrid, DvrMatchesReference) {
  for (const auto& [normalize, finer] : {std::pair{false, 1}, {true, 1}, {false, 0}, {false, 2}}) {
    runtime::RenderSettings s = adaptive_settings(runtime::RenderMode::Dvr);
    s.field.normalize = normalize;
    s.grid_depth_finer = finer;
    auto f = prepare(plummer(20000), make_camera(96, 80, {3.0, 0.3, 8.0}, {3.0, 0.3, 0.0}), s);
    const auto gl = gl_renderer().render(f->frame());
    const auto ref = runtime::ReferenceRenderer().render(f->frame());
    const ImageDiff d = compare(gl.image, ref.image);
    EXPECT_LT(d.rel_l2, 1e-4) << "normalize " << normalize << " finer " << finer;
    EXPECT_LT(d.max_rel_peak, 5e-4) << "normalize " << normalize << " finer " << finer;
    const auto& g = gl.stats.extra["grid"];
    EXPECT_EQ(g["depth_finer"].get<int>(), finer);
    EXPECT_GT(g["interpolated_particles"].get<int>(), 0);  // the particle LOD takes part
    EXPECT_EQ(g, ref.stats.extra["grid"]);
    int levels = 0;
    for (const auto& n : g["bricks_per_level"]) levels += n.get<int>() > 0;
    EXPECT_GE(levels, 3);
    EXPECT_GT(g["empty_bricks"].get<int>(), g["bricks"].get<int>() / 20);
    EXPECT_LT(g["vertices_resampled"].get<double>(), 0.5 * g["full_grid_vertices"].get<double>());
  }
}

// Iso / mixed: as IsoAndMixedMatchReference of the full grid (a crossing flips where a sample
// sits within float error of an iso value): at most 1% of the pixels beyond 1e-2, mean 1e-3.
TEST(AdaptiveGrid, IsoAndMixedMatchReference) {
  for (const auto mode : {runtime::RenderMode::Iso, runtime::RenderMode::Mixed}) {
    auto f = prepare(plummer(20000), make_camera(96, 80, {3.0, 0.3, 8.0}, {3.0, 0.3, 0.0}),
                     adaptive_settings(mode));
    const auto gl = gl_renderer().render(f->frame());
    const auto ref = runtime::ReferenceRenderer().render(f->frame());
    // Both ray-casting variants ran: bricks beside another level's, and the others.
    const auto seams = gl.stats.extra["bricks_marched_at_seams"].get<int>();
    EXPECT_GT(seams, 0);
    EXPECT_LT(seams, gl.stats.extra["bricks_marched"].get<int>());
    const ImageDiff d = compare(gl.image, ref.image, 1e-2);
    EXPECT_LT(d.frac_above, 0.01) << runtime::mode_name(mode);
    EXPECT_LT(d.mean_abs, 1e-3) << runtime::mode_name(mode);
    int opaque = 0;
    for (int j = 0; j < ref.image.height; ++j)
      for (int i = 0; i < ref.image.width; ++i) opaque += ref.image.at(i, j, 3) > 0.5;
    EXPECT_GT(opaque, ref.image.width * ref.image.height / 20) << runtime::mode_name(mode);
  }
}

// An opaque surface filling most of the view: rays terminate on it, so the bricks behind it retire
// (brick_renderer.cpp: tiles whose rays, and those of the tiles within two, all terminated are
// neither resampled, stitched nor marched). That changes no pixel: bounds as above.
TEST(AdaptiveGrid, TilesBehindAnOpaqueSurfaceRetire) {
  runtime::RenderSettings s = adaptive_settings(runtime::RenderMode::Iso);
  s.iso_values = {0.02};
  s.iso_opacity = 1.0;
  auto f = prepare(plummer(20000), make_camera(192, 160, {0.0, 0.0, 3.0}, {0.0, 0.0, 0.0}), s);
  const auto gl = gl_renderer().render(f->frame());
  const auto ref = runtime::ReferenceRenderer().render(f->frame());
  EXPECT_GT(gl.stats.extra["bricks_retired"].get<int>(), 0);
  const ImageDiff d = compare(gl.image, ref.image, 1e-2);
  EXPECT_LT(d.frac_above, 0.01);
  EXPECT_LT(d.mean_abs, 1e-3);
  int opaque = 0;
  for (int j = 0; j < ref.image.height; ++j)
    for (int i = 0; i < ref.image.width; ++i) opaque += ref.image.at(i, j, 3) > 0.99;
  // The surface covers the middle; the corners' rays run on, so the frame is not over early.
  EXPECT_GT(opaque, ref.image.width * ref.image.height * 8 / 10);
  EXPECT_LT(opaque, ref.image.width * ref.image.height);
}

// A water column's free surface at the default c (level 1 here): its silhouettes are where rays
// graze the surface, and a crossing between two samples 2^L slices apart is missed or invented,
// flipping the pixel. The depth lattice one level finer (the default) must keep a good part of
// that away. Measured (6,000 particles, 320×180): 3.6e-2 rel. L2 against the exact image, 5.7e-2
// with depth lattices as coarse as the columns; bounds 1.5× the first and 0.8 of the ratio.
TEST(AdaptiveGrid, FinerDepthLatticesKeepSilhouettes) {
  gen::DamBreakOptions o;
  o.n = 6000;
  const gen::DamBreakScene scene = gen::make_dam_break(o);
  runtime::RenderSettings s;
  s.mode = runtime::RenderMode::Iso;
  s.grid = runtime::GridKind::Adaptive;
  s.iso_values = {500.0};
  s.resample_max_radius_cells = runtime::kIsoResampleMaxRadius;
  auto f = prepare(scene.batch, make_camera(320, 180, {3.5, 2.5, 6.5}, {0.5, 1.0, 0.26}, 30.0), s);
  const auto finer = gl_renderer().render(f->frame());
  f->settings.grid_depth_finer = 0;
  const auto coarse = gl_renderer().render(f->frame());
  f->settings.grid = runtime::GridKind::Full;
  f->settings.resample_max_radius_cells = 0.0;
  const auto exact = runtime::ReferenceRenderer().render(f->frame());
  const double e1 = compare(finer.image, exact.image).rel_l2;
  const double e0 = compare(coarse.image, exact.image).rel_l2;
  std::printf("dam break iso: rel. L2 %.3g (depth as coarse as the columns: %.3g)\n", e1, e0);
  EXPECT_GT(finer.stats.extra["grid"]["bricks_per_level"][1].get<int>(), 0);  // level 1 here
  EXPECT_LT(e1, 5.4e-2);
  EXPECT_LT(e1, 0.8 * e0);
}

// The adaptive grid's own error against the exact full-grid reference at c = 1, beside the full
// grid's with its default particle level of detail. Measured (this scene, 96×80): dvr 2.9e-3
// (full grid, 8 cells: 2.3e-3; mostly the particle LOD's), iso 7.7e-3 (full grid, 16 cells:
// 7e-7, no particle here is that wide), the iso figure dominated by silhouette pixels that flip
// where the lattice's interpolant shifts the surface by a fraction of a cell. Bounds: the
// measured values with a factor 1.5.
TEST(AdaptiveGrid, ErrorAgainstFullGrid) {
  for (const auto mode : {runtime::RenderMode::Dvr, runtime::RenderMode::Iso}) {
    runtime::RenderSettings s = adaptive_settings(mode);
    auto f = prepare(plummer(20000), make_camera(96, 80, {3.0, 0.3, 8.0}, {3.0, 0.3, 0.0}), s);
    const auto adaptive = gl_renderer().render(f->frame());
    f->settings.grid = runtime::GridKind::Full;
    f->settings.resample_max_radius_cells = mode == runtime::RenderMode::Dvr ? 8.0 : 16.0;
    const auto lod = gl_renderer().render(f->frame());
    f->settings.resample_max_radius_cells = 0.0;
    const auto full = runtime::ReferenceRenderer().render(f->frame());
    const ImageDiff d = compare(adaptive.image, full.image);
    std::printf("%s: adaptive vs full rel. L2 %.3g (full grid with its particle LOD: %.3g)\n",
                runtime::mode_name(mode), d.rel_l2, compare(lod.image, full.image).rel_l2);
    EXPECT_LT(d.rel_l2, mode == runtime::RenderMode::Dvr ? 4.3e-3 : 1.2e-2);
  }
}

}  // namespace
}  // namespace sphstream::test
