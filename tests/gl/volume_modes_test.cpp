// dvr / iso / mixed (slab_renderer.h) against the double-precision reference at the same
// discretisation (same perspective grid, same baked transfer function).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "gl/gl_fixture.h"
#include "runtime/core/perspective_grid.h"
#include "runtime/reference/reference_renderer.h"

namespace sphstream::test {
namespace {

runtime::RenderSettings volume_settings(runtime::RenderMode mode) {
  runtime::RenderSettings s;
  s.mode = mode;
  s.iso_values = {0.02, 0.2};
  s.iso_opacity = 0.6;
  s.log_scale = true;
  s.resample_max_radius_cells = 0.0;  // exact resampling (the level of detail: lod_test.cpp)
  return s;
}

// DVR: the vertex values agree to ~1e-6 in L2 (resample_test) but small values near support
// edges carry relative errors up to ~1e-3 (they are also nearly transparent); T multiplies up to
// ~1600 float exps and the colour sums as many segments (blocked per slab), worst case
// ~1600·u ≈ 1e-4 relative. Bounds 1e-4 in L2 and 5e-4 of the peak (measured: 1.7e-6 and 2.7e-6).
TEST(VolumeModes, DvrMatchesReference) {
  for (const bool normalize : {false, true}) {
    runtime::RenderSettings s = volume_settings(runtime::RenderMode::Dvr);
    s.field.normalize = normalize;
    auto f = prepare(plummer(20000), make_camera(96, 80), s);
    const auto gl = gl_renderer().render(f->frame());
    const auto ref = runtime::ReferenceRenderer().render(f->frame());
    const ImageDiff d = compare(gl.image, ref.image);
    EXPECT_LT(d.rel_l2, 1e-4) << "normalize " << normalize;
    EXPECT_LT(d.max_rel_peak, 5e-4) << "normalize " << normalize;
    EXPECT_EQ(gl.stats.slabs_processed, gl.stats.slabs_total);
    EXPECT_EQ(gl.stats.grid_slices, ref.stats.grid_slices);
    EXPECT_GT(gl.stats.particles_resampled, 0u);
  }
}

// Iso / mixed: a crossing's existence flips where a vertex value sits within float error of an
// iso value, and such a pixel then differs by up to the surface's whole contribution; this
// happens at silhouettes and grazing hits only. Bound: at most 1% of the pixels differ by more
// than 1e-2 (of colours <= 1 for iso), mean absolute error 1e-3 (measured on this scene:
// no pixel above 1e-2; mean 2.4e-8 iso, 5e-7 mixed).
TEST(VolumeModes, IsoAndMixedMatchReference) {
  for (const auto mode : {runtime::RenderMode::Iso, runtime::RenderMode::Mixed}) {
    auto f = prepare(plummer(20000), make_camera(96, 80), volume_settings(mode));
    const auto gl = gl_renderer().render(f->frame());
    const auto ref = runtime::ReferenceRenderer().render(f->frame());
    const ImageDiff d = compare(gl.image, ref.image, 1e-2);
    EXPECT_LT(d.frac_above, 0.01) << runtime::mode_name(mode);
    EXPECT_LT(d.mean_abs, 1e-3) << runtime::mode_name(mode);
    // Not vacuous: the surfaces are hit by a good part of the image.
    int opaque = 0;
    for (int j = 0; j < ref.image.height; ++j)
      for (int i = 0; i < ref.image.width; ++i) opaque += ref.image.at(i, j, 3) > 0.5;
    EXPECT_GT(opaque, ref.image.width * ref.image.height / 20) << runtime::mode_name(mode);
  }
}

// An opaque surface filling the view: every ray terminates at the front of the sphere, so the
// slabs behind it are skipped — and the image is still the reference's.
TEST(VolumeModes, EarlyTerminationSkipsSlabs) {
  runtime::RenderSettings s = volume_settings(runtime::RenderMode::Iso);
  s.iso_values = {0.04};  // ρ(r) = 0.04 at r ≈ 1.0
  s.iso_opacity = 1.0;
  runtime::Camera cam = make_camera(64, 64, {0, 0, 4}, {0, 0, 0}, 15.0);
  cam.z_near = 1.0;
  cam.z_far = 9.0;
  auto f = prepare(plummer(20000), cam, s);
  const auto gl = gl_renderer().render(f->frame());
  const auto ref = runtime::ReferenceRenderer().render(f->frame());
  // The surface's front lies at z ≈ 3 (3.1 at the image corners): every slab starting behind
  // z = 3.5 must be skipped.
  const runtime::PerspectiveGrid grid(f->view, cam.z_near, cam.z_far);
  const int S = gl.stats.extra["slab_slices"].get<int>();
  const int first_behind = int(std::ceil(grid.slice_of_depth(3.5) / S));
  ASSERT_LT(first_behind, gl.stats.slabs_total);
  EXPECT_GE(gl.stats.slabs_skipped, gl.stats.slabs_total - first_behind);
  EXPECT_EQ(gl.stats.slabs_processed + gl.stats.slabs_skipped, gl.stats.slabs_total);
  for (int j = 0; j < 64; ++j)
    for (int i = 0; i < 64; ++i) ASSERT_EQ(gl.image.at(i, j, 3), 1.0f) << i << "," << j;
  const ImageDiff d = compare(gl.image, ref.image, 1e-2);
  EXPECT_LT(d.frac_above, 0.01);
  EXPECT_LT(d.mean_abs, 1e-3);
}

// Camera inside the data with a near plane cutting through the supports of the particles in
// front of it (and behind it: their supports reach z > 0).
TEST(VolumeModes, CameraInsideDataWithStraddlingParticles) {
  runtime::Camera cam = make_camera(64, 64, {0, 0, 0.6}, {0, 0, 0}, 60.0);
  cam.z_near = 0.05;
  cam.z_far = 6.0;
  runtime::RenderSettings s = volume_settings(runtime::RenderMode::Dvr);
  auto f = prepare(plummer(20000), cam, s);
  const auto gl = gl_renderer().render(f->frame());
  const auto ref = runtime::ReferenceRenderer().render(f->frame());
  const ImageDiff d = compare(gl.image, ref.image);
  EXPECT_LT(d.rel_l2, 1e-4);  // as in DvrMatchesReference
  EXPECT_LT(d.max_rel_peak, 5e-4);
}

// A signed field: the Plummer sphere's InternalEnergy minus its median, so that half the particles
// are negative and empty space (field 0) lies inside the range.
const formats::ParticleBatch& signed_plummer() {
  static const formats::ParticleBatch b = [] {
    formats::ParticleBatch c = plummer(20000);
    std::vector<double>& u = c.fields.at("InternalEnergy");
    std::vector<double> sorted = u;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    const double median = sorted[sorted.size() / 2];
    for (double& x : u) x -= median;
    return c;
  }();
  return b;
}

// The coverage (compositing.h) in both backends: DVR with viridis (field 0 at t ≈ 1/2, opacity
// ≈ 1/2 there) and with the auto diverging map, iso-surfaces at 0 and at a negative value, within
// the tolerances above; empty space is transparent in both.
TEST(VolumeModes, CoverageOfASignedFieldMatchesReference) {
  for (const char* tf : {"viridis", "auto"}) {
    runtime::RenderSettings s = volume_settings(runtime::RenderMode::Dvr);
    s.field.name = "InternalEnergy";
    s.log_scale = false;
    s.tf = tf;
    // From z = 20 the sphere (truncated at r = 4, supports of its outskirts within r < 8) leaves
    // the image's corners empty.
    auto f = prepare(signed_plummer(), make_camera(96, 80, {0.0, 0.0, 20.0}), s);
    ASSERT_TRUE(f->settings.coverage) << tf;
    const auto gl = gl_renderer().render(f->frame());
    const auto ref = runtime::ReferenceRenderer().render(f->frame());
    const ImageDiff d = compare(gl.image, ref.image);
    EXPECT_LT(d.rel_l2, 1e-4) << tf;
    EXPECT_LT(d.max_rel_peak, 5e-4) << tf;
    EXPECT_EQ(gl.image.at(0, 0, 3), 0.0f) << tf;
    EXPECT_EQ(ref.image.at(0, 0, 3), 0.0f) << tf;
    EXPECT_GT(ref.image.at(48, 40, 3), 0.1f) << tf;  // the centre shows the field
  }
  for (const auto mode : {runtime::RenderMode::Iso, runtime::RenderMode::Mixed}) {
    runtime::RenderSettings s = volume_settings(mode);
    s.field.name = "InternalEnergy";
    s.log_scale = false;
    const std::vector<double>& u = signed_plummer().fields.at("InternalEnergy");
    s.iso_values = {0.0, 0.3 * *std::min_element(u.begin(), u.end())};
    auto f = prepare(signed_plummer(), make_camera(96, 80), s);
    ASSERT_TRUE(f->settings.coverage) << runtime::mode_name(mode);
    const auto gl = gl_renderer().render(f->frame());
    const auto ref = runtime::ReferenceRenderer().render(f->frame());
    const ImageDiff d = compare(gl.image, ref.image, 1e-2);
    EXPECT_LT(d.frac_above, 0.01) << runtime::mode_name(mode);
    EXPECT_LT(d.mean_abs, 1e-3) << runtime::mode_name(mode);
    int opaque = 0;
    for (int j = 0; j < ref.image.height; ++j)
      for (int i = 0; i < ref.image.width; ++i) opaque += ref.image.at(i, j, 3) > 0.3;
    EXPECT_GT(opaque, ref.image.width * ref.image.height / 50) << runtime::mode_name(mode);
  }
}

TEST(VolumeModes, EmptyFrustumGivesBlackImageFast) {
  auto f = prepare(plummer(20000), make_camera(128, 128, {0, 0, 8}, {0, 0, 20}),
                   volume_settings(runtime::RenderMode::Mixed));
  const auto gl = gl_renderer().render(f->frame());
  ASSERT_EQ(gl.image.channels, 4);
  for (float v : gl.image.pixels) ASSERT_EQ(v, 0.0f);
  EXPECT_LT(gl.stats.stage_seconds.at("total"), 0.05);
}

}  // namespace
}  // namespace sphstream::test
