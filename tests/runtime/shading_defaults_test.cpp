// The defaults of the volume modes that follow the data (resolve_settings): the coverage that
// keeps empty space transparent for a signed field (dvr and iso, reference renderer), the
// diverging transfer function of a field of both signs, and the absorption from the particles'
// opacity length (opacity_length.h) against the exact optical depth of a lattice slab.
#include <gtest/gtest.h>

#include <cmath>

#include "runtime/core/compositing.h"
#include "runtime/core/opacity_length.h"
#include "runtime/core/transfer_function.h"
#include "runtime/reference/reference_renderer.h"
#include "scene_fixture.h"

namespace sphstream::runtime {
namespace {

// A lattice ball (spacing d, h = 1.2 d, w = d³ so C ≈ 1 inside) at depth cz, radius R, of field
// value A = −1 in front of the plane z = cz and +1 behind it.
ViewParticles signed_ball(double cz, double R, double d) {
  ViewParticles p;
  const int n = int(R / d);
  for (int a = -n; a <= n; ++a)
    for (int b = -n; b <= n; ++b)
      for (int c = -n; c <= n; ++c) {
        if (a * a + b * b + c * c > n * n) continue;
        const double w = d * d * d, value = c < 0 ? -1.0 : 1.0;
        test::add_particle(p, a * d, b * d, cz + (c + 0.5) * d, 1.2 * d, w * value, w);
      }
  p.value_min = -1.0;
  p.value_max = 1.0;
  return p;
}

TEST(Coverage, FadeIsASmoothstepToHalfCoverage) {
  EXPECT_EQ(coverage_fade(0.0), 0.0);
  EXPECT_EQ(coverage_fade(-1.0), 0.0);
  EXPECT_DOUBLE_EQ(coverage_fade(0.25), 0.5);
  EXPECT_EQ(coverage_fade(kCoverageFull), 1.0);
  EXPECT_EQ(coverage_fade(1.0), 1.0);
  EXPECT_DOUBLE_EQ(segment_opacity(0.8, 0.0, 0.5), 0.8 * 0.5);
  EXPECT_DOUBLE_EQ(crossing_opacity(0.6, 0.0, 1.0, 0.25), 0.6 * 0.5);
}

// viridis over [−1, 1] gives field value 0 (empty space) the opacity 1/2: without the coverage
// a ray that misses the ball is fogged by the whole depth range; with it, exactly transparent.
TEST(Coverage, EmptySpaceOfASignedFieldIsTransparent) {
  const ViewTransform view(test::axis_camera(24, 24, 0.2));
  const ViewParticles p = signed_ball(6.0, 0.6, 0.1);
  const DepthRange depth = fit_depth_range(p);
  RenderSettings s;
  s.mode = RenderMode::Dvr;
  s.tf = "viridis";
  s = resolve_settings(s, p, depth);
  ASSERT_GT(opacity_at_zero(s), 0.4);
  ASSERT_TRUE(s.coverage);
  const RenderResult with = ReferenceRenderer().render({view, p, depth, s});
  s.coverage = false;
  const RenderResult without = ReferenceRenderer().render({view, p, depth, s});
  // Corner pixel: its ray passes 1.2·6·0.2·√2 ≈ 1.2 away from the axis, outside every support.
  EXPECT_EQ(with.image.at(0, 0, 3), 0.0f);
  EXPECT_EQ(with.image.at(0, 0, 0), 0.0f);
  EXPECT_GT(without.image.at(0, 0, 3), 0.05f);
  // Through the ball both see the field: |A| = 1 is opaque either way.
  EXPECT_GT(with.image.at(12, 12, 3), 0.5f);
  EXPECT_NEAR(with.image.at(12, 12, 3), without.image.at(12, 12, 3), 0.05);
}

// Iso value 0 on the signed ball: the surface between the halves (C ≈ 1 there) is drawn, the
// crossing where the positive half falls to the 0 of empty space (C → 0) is not.
TEST(Coverage, NoIsoSurfaceWhereTheFieldMeetsEmptySpace) {
  const ViewTransform view(test::axis_camera(24, 24, 0.2));
  const ViewParticles p = signed_ball(6.0, 0.6, 0.1);
  const DepthRange depth = fit_depth_range(p);
  RenderSettings s;
  s.mode = RenderMode::Iso;
  s.iso_values = {0.0};
  s.iso_opacity = 0.5;
  s.range_min = -1.0;
  s.range_max = 1.0;
  s = resolve_settings(s, p, depth);
  ASSERT_TRUE(s.coverage);
  const ReferenceRay with = reference_trace_ray({view, p, depth, s}, 12, 12);
  s.coverage = false;
  const ReferenceRay without = reference_trace_ray({view, p, depth, s}, 12, 12);
  ASSERT_EQ(without.hit_depths.size(), 2u);  // the middle plane and the ball's back
  EXPECT_NEAR(without.hit_depths[0], 6.0, 0.1);
  EXPECT_NEAR(without.transmittance, 0.25, 1e-12);
  EXPECT_NEAR(with.transmittance, 0.5, 1e-6);  // only the middle plane, at full coverage
}

TEST(AutoTransferFunction, DivergingForASignedFieldElseViridis) {
  ViewParticles p;
  test::add_particle(p, 0.0, 0.0, 5.0, 0.5, 1.0, 1.0);
  const DepthRange depth = fit_depth_range(p);
  RenderSettings s;
  s.mode = RenderMode::Dvr;
  p.value_min = -2.0, p.value_max = 1.0;
  RenderSettings r = resolve_settings(s, p, depth);
  EXPECT_EQ(r.tf, kDivergingTf);
  EXPECT_EQ(r.range_min, -2.0);
  EXPECT_EQ(r.range_max, 2.0);
  // The centre (field value 0) is transparent, both ends opaque; blue below, red above.
  const TransferFunction tf = TransferFunction::from_spec(r.tf);
  EXPECT_EQ(tf.sample(0.5)[3], 0.0);
  EXPECT_EQ(tf.sample(0.0)[3], 1.0);
  EXPECT_EQ(tf.sample(1.0)[3], 1.0);
  EXPECT_DOUBLE_EQ(tf.sample(0.75)[3], 0.5);
  EXPECT_GT(tf.sample(0.0)[2], tf.sample(0.0)[0]);
  EXPECT_GT(tf.sample(1.0)[0], tf.sample(1.0)[2]);
  EXPECT_DOUBLE_EQ(tf_coordinate(0.0, r), 0.5);
  // A given end is the user's.
  s.range_max = 0.5;
  r = resolve_settings(s, p, depth);
  EXPECT_EQ(r.tf, kDivergingTf);
  EXPECT_EQ(r.range_min, -2.0);
  EXPECT_EQ(r.range_max, 0.5);
  // One sign, or a log scale: viridis over the fitted range, as before.
  s.range_max = std::nan("");
  p.value_min = 0.1;
  r = resolve_settings(s, p, depth);
  EXPECT_EQ(r.tf, "viridis");
  EXPECT_EQ(r.range_min, 0.1);
  EXPECT_EQ(r.range_max, 1.0);
  p.value_min = -2.0;
  s.log_scale = true;
  EXPECT_EQ(resolve_settings(s, p, depth).tf, "viridis");
  // The user's map stays.
  s.log_scale = false;
  s.tf = "magma";
  EXPECT_EQ(resolve_settings(s, p, depth).tf, "magma");
}

// A slab of nx × nx × nz particles on a lattice of spacing d facing the camera, each of volume
// w = d³ and value 1 with opacity α = 1/2 (a flat transfer function above field value 1/2): a ray
// through it has the opacity length Λ = α·nz·d·|d_ray| exactly; the estimate's error is the
// lattice's sampling by 8 × 8 columns per bin (cloud-in-cell: ~(1/8)² ≈ 2%).
TEST(OpacityLength, MatchesTheExactOpticalDepthOfALatticeSlab) {
  const int nx = 256, nz = 4;
  const double d = 0.01, z0 = 10.0;
  ViewParticles p;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < nx; ++j)
      for (int i = 0; i < nx; ++i) {
        const double w = d * d * d;
        test::add_particle(p, (i - 0.5 * (nx - 1)) * d, (j - 0.5 * (nx - 1)) * d,
                           z0 + (k + 0.5) * d, 1.2 * d, w, w);
      }
  p.value_min = p.value_max = 1.0;
  RenderSettings s;
  s.mode = RenderMode::Dvr;
  s.tf = R"({"points": [{"t": 0, "rgb": [1, 1, 1], "alpha": 0}, {"t": 0.25, "rgb": [1, 1, 1],
             "alpha": 0.5}, {"t": 1, "rgb": [1, 1, 1], "alpha": 0.5}]})";
  s.range_min = 0.0;
  s.range_max = 2.0;
  const double u_max = 0.5 * nx * d / z0;  // the slab's half-angle: |d_ray| <= √(1 + 2u²)
  const double exact = 0.5 * nz * d, ray_max = std::sqrt(1.0 + 2.0 * u_max * u_max);
  const double lambda = max_opacity_length(p, s);
  std::printf("lattice slab: estimated max opacity length %.6g, exact %.6g to %.6g\n", lambda,
              exact, exact * ray_max);
  EXPECT_GT(lambda, exact * 0.97);
  EXPECT_LT(lambda, exact * ray_max * 1.03);
  // resolve_settings takes the densest ray to optical depth kDefaultOpticalDepth.
  const DepthRange depth = fit_depth_range(p);
  const RenderSettings r = resolve_settings(s, p, depth);
  EXPECT_DOUBLE_EQ(r.absorption, kDefaultOpticalDepth / lambda);
  EXPECT_EQ(r.emission, r.absorption);
  // Without volumes (no density): the depth-range rule.
  p.w.clear();
  EXPECT_TRUE(std::isnan(max_opacity_length(p, s)));
  EXPECT_DOUBLE_EQ(resolve_settings(s, p, depth).absorption, 4.0 / (depth.z_far - depth.z_near));
}

}  // namespace
}  // namespace sphstream::runtime
