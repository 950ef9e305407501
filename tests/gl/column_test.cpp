// Column mode (column_splatter.h) against the exact double-precision reference.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>

#include "formats/snapshot_reader.h"
#include "gl/gl_fixture.h"
#include "runtime/core/column_splats.h"
#include "runtime/reference/reference_renderer.h"

namespace sphstream::test {
namespace {

// LOD off: the GPU evaluates the same line integral per pixel in float. Error sources: the
// perpendicular distance R from float positions (~1e-7·z absolute, h >= κz so ~1e-5 relative in
// b at 128 rows, mostly cancelling in the sum), and linear interpolation of the 4096-entry
// f(b) table (step 4.9e-4: error <= step²/8·max|f''| ≈ 1e-7 of f(0)). Measured ~5e-7 in L2.
TEST(Column, ExactSplattingMatchesReference) {
  for (const auto kernel : {runtime::KernelType::CubicSplineM4, runtime::KernelType::WendlandC2}) {
    runtime::RenderSettings s = column_settings(0.0);
    s.kernel = kernel;
    auto f = prepare(plummer(20000), make_camera(128, 96), s);
    const auto gl = gl_renderer().render(f->frame());
    const auto ref = runtime::ReferenceRenderer().render(f->frame());
    const ImageDiff d = compare(gl.image, ref.image);
    EXPECT_LT(d.rel_l2, 1e-5) << runtime::kernel_name(kernel);
    EXPECT_LT(d.max_rel_peak, 1e-4) << runtime::kernel_name(kernel);
    EXPECT_EQ(gl.stats.extra["splat_levels"], 1);
    EXPECT_GT(gl.stats.particle_pixel_pairs, 0u);
  }
}

// LOD on (default 16 px): a particle wider than 16 px is splatted at a level 2^L coarser, where
// its radius r is 8–16 level pixels, and upsampled. Bilinear interpolation of the footprint
// q f(R/h)/h² would err by ≈ Δ²/8·|F''| ≈ 0.75/r² of that particle's peak (|f''|/f ≈ 1.5 for
// M4), i.e. <= 1.2% at r = 8 for an isolated particle; the degree-7 Lagrange interpolation the
// levels take (column_splats.h) measured 1.9e-4 rel. L2 for an isolated footprint at r ≈ 9
// (ExtremeCases; 1.9e-3 with the cubic convolution before it); overlapping particles of
// different levels and phases average this down. Measured on this close-up (2e4 particles,
// 128², eye at 5a, most of the column in LOD particles) with bilinear upsampling 6.3e-4 /
// 9.1e-4 (rel. L2 / max of peak), with cubic 2.0e-4 / 4.4e-4, with Lagrange 2.0e-4 / 4.3e-4:
// the small image's few coarse level pixels, clamped at its edges, not the interpolation, set
// the error. With the levels' margins (column_splats.h's level_margin) that reach past the
// edges, 1.8e-6 / 2.0e-6, as the cpu renderer's. Bound 2e-5 in L2, 4e-5 of the peak: about 10
// times the measure, below ε(8) = 2.9e-4 of an isolated footprint at the level's narrowest.
TEST(Column, LevelOfDetailWithinStatedBound) {
  auto f = prepare(plummer(20000), make_camera(128, 128, {0, 0, 5}), column_settings(16.0));
  const auto gl = gl_renderer().render(f->frame());
  const auto ref = runtime::ReferenceRenderer().render(f->frame());
  ASSERT_GT(gl.stats.extra["splat_levels"].get<int>(), 2);  // coarse levels are in use
  const ImageDiff d = compare(gl.image, ref.image);
  EXPECT_LT(d.rel_l2, 2e-5);
  EXPECT_LT(d.max_rel_peak, 4e-5);
  // The level of detail must actually save (particle, pixel) pairs: 0.597 of them here (0.564
  // before the levels' margins, which take a large share of a 128² image's coarse levels).
  auto exact = prepare(plummer(20000), make_camera(128, 128, {0, 0, 5}), column_settings(0.0));
  const auto gl_exact = gl_renderer().render(exact->frame());
  EXPECT_LT(double(gl.stats.particle_pixel_pairs),
            0.65 * double(gl_exact.stats.particle_pixel_pairs));
}

// A column density is a sum of non-negative terms, so no pixel may be below 0: the blended
// levels' float rounding left -1e-11 against a peak of 2e-4 on real data. The real z = 0
// cosmological box, default look (LOD levels on), checked over every pixel.
TEST(Column, NoPixelBelowZero) {
  formats::ReadOptions options;
  const formats::ParticleBatch box = formats::read_snapshot(
      {std::string(SPHSTREAM_SHARED_DATA) + "/gadget2-lcdm-gas-z0.hdf5"}, options);
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  for (std::size_t i = 0; i < box.size(); ++i) {
    const double p[3] = {box.x[i], box.y[i], box.z[i]};
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], p[a]), hi[a] = std::max(hi[a], p[a]);
  }
  const glm::dvec3 centre(0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), 0.5 * (lo[2] + hi[2]));
  const double side = hi[0] - lo[0];
  for (const double distance : {0.05, 0.3, 0.7, 1.5}) {
    auto f =
        prepare(box, make_camera(128, 128, centre + glm::dvec3(0.2, 0.1, distance) * side, centre),
                column_settings(16.0));
    const auto gl = gl_renderer().render(f->frame());
    ASSERT_GT(*std::max_element(gl.image.pixels.begin(), gl.image.pixels.end()), 0.0f);
    EXPECT_GE(*std::min_element(gl.image.pixels.begin(), gl.image.pixels.end()), 0.0f) << distance;
  }
}

// Particles straddling the near plane take the partial integrals g(b, u): the 256×256 table is
// interpolated bilinearly (steps 0.0157 in u, 0.0078 in b: error ~ step²/8·|g''| ≈ 3e-5 of f(0)
// per particle, checked on the CPU: max 1.9e-5), so the bound is looser than for full integrals.
// LOD off, so only the clipping is tested.
TEST(Column, NearAndFarPlanesClipSupports) {
  runtime::Camera cam = make_camera(96, 96, {0, 0, 2.0}, {0, 0, 0}, 60.0);
  cam.z_near = 1.5;  // cuts through the densest part of the sphere
  cam.z_far = 3.0;
  auto f = prepare(plummer(20000), cam, column_settings(0.0));
  const auto gl = gl_renderer().render(f->frame());
  const auto ref = runtime::ReferenceRenderer().render(f->frame());
  const ImageDiff d = compare(gl.image, ref.image);
  EXPECT_LT(d.rel_l2, 1e-4);
  EXPECT_LT(d.max_rel_peak, 2e-4);
  // Clipping removed mass: the clipped image is well below the unclipped one at the centre.
  runtime::Camera open = cam;
  open.z_near = open.z_far = 0.0;
  auto g = prepare(plummer(20000), open, column_settings(0.0));
  const auto full = gl_renderer().render(g->frame());
  EXPECT_LT(gl.image.at(48, 48), 0.9 * full.image.at(48, 48));
}

TEST(Column, EmptyFrustumGivesBlackImageFast) {
  auto f =
      prepare(plummer(20000), make_camera(128, 128, {0, 0, 8}, {0, 0, 20}), column_settings(16));
  ASSERT_EQ(f->particles.size(), 0u);
  const auto gl = gl_renderer().render(f->frame());
  for (float v : gl.image.pixels) ASSERT_EQ(v, 0.0f);
  EXPECT_LT(gl.stats.stage_seconds.at("total"), 0.05);
}

// The GL renderer prepares and draws a column frame in parts too (column_splatter.h): parts of
// 997 and 4096 particles against one part of all of them. Blending adds each pixel's terms in
// draw order, so only that order changes: the cpu renderer's bounds (tests/cpu/
// world_frame_test.cpp: each pixel within 1e-5 of its value, 1e-6 rel. L2), the integer figures
// exactly. A Plummer sphere partly in view, exact and with levels.
TEST(Column, PartsAddUpToTheWholeFrame) {
  const runtime::Camera cam = make_camera(96, 64, {0.8, 0.3, 2.5}, {1.5, 0.0, 0.0}, 50.0);
  for (const double lod : {0.0, 3.0}) {
    auto f = prepare(plummer(20000), cam, column_settings(lod));
    const std::size_t n = runtime::column_particles(f->frame());
    gl_renderer().set_column_part(n);
    const auto one = gl_renderer().render(f->frame());
    ASSERT_EQ(one.stats.extra["prepare_parts"], 1);
    const float peak = *std::max_element(one.image.pixels.begin(), one.image.pixels.end());
    ASSERT_GT(peak, 0.0f);
    for (const std::size_t part : {std::size_t(997), std::size_t(4096)}) {
      gl_renderer().set_column_part(part);
      const auto parts = gl_renderer().render(f->frame());
      EXPECT_EQ(parts.stats.extra["prepare_parts"], (n + part - 1) / part);
      EXPECT_EQ(parts.stats.particle_pixel_pairs, one.stats.particle_pixel_pairs);
      EXPECT_EQ(parts.stats.extra["splat_levels"], one.stats.extra["splat_levels"]);
      EXPECT_EQ(parts.stats.extra["splats_clipped"], one.stats.extra["splats_clipped"]);
      const double estimate = one.stats.extra["lod_error_estimate"];  // over the image's norm
      EXPECT_NEAR(parts.stats.extra["lod_error_estimate"].get<double>(), estimate, 1e-6 * estimate);
      ASSERT_EQ(parts.image.pixels.size(), one.image.pixels.size());
      double diff2 = 0.0, ref2 = 0.0;
      for (std::size_t k = 0; k < one.image.pixels.size(); ++k) {
        const double a = one.image.pixels[k], d = double(parts.image.pixels[k]) - a;
        EXPECT_LE(std::abs(d), 1e-5 * std::abs(a) + 1e-7 * peak) << "pixel " << k;
        diff2 += d * d;
        ref2 += a * a;
      }
      EXPECT_LT(std::sqrt(diff2 / ref2), 1e-6) << "LOD " << lod << ", parts of " << part;
      EXPECT_GT(diff2, 0.0) << "LOD " << lod;  // the sums were reordered: the parts were made
    }
  }
  gl_renderer().set_column_part(runtime::kColumnPart);
}

}  // namespace
}  // namespace sphstream::test
