// The fitted depth range keeps every particle in front of the camera: one smoothing length
// spanning 1e8 among particles of 0.1 (the camera inside its support) used to floor the near
// plane at 1e-6 of the overall far, 200 units out, past every other particle (image ~0).
#include <gtest/gtest.h>

#include "runtime/core/view_particles.h"

namespace sphstream::runtime {
namespace {

void add(ViewParticles& p, double z, double h) {
  p.x.push_back(0.0), p.y.push_back(0.0), p.z.push_back(z), p.h.push_back(h), p.q.push_back(1.0);
}

TEST(DepthRange, AHugeSupportAroundTheCameraClipsNoOtherParticle) {
  ViewParticles p;
  for (int i = 0; i < 10; ++i) add(p, 5.0 + 0.1 * i, 0.1);
  add(p, 3.0, 1e8);  // its support holds the camera
  const DepthRange d = fit_depth_range(p);
  EXPECT_GT(d.z_near, 0.0);
  EXPECT_LE(d.z_near, 5.0 - 0.2);  // the nearest small particle's support front
  EXPECT_DOUBLE_EQ(d.z_far, 3.0 + 2e8);
}

TEST(DepthRange, NearIsTheNearestFrontWhenAllSupportsLieAhead) {
  ViewParticles p;
  add(p, 10.0, 1.0);
  add(p, 20.0, 2.0);
  const DepthRange d = fit_depth_range(p);
  EXPECT_DOUBLE_EQ(d.z_near, 8.0);
  EXPECT_DOUBLE_EQ(d.z_far, 24.0);
}

TEST(DepthRange, ACameraInsideOneSupportFloorsNearAtItsOwnDepth) {
  ViewParticles p;
  add(p, 0.5, 1.0);  // support [-1.5, 2.5]: near floored at 2.5e-6
  const DepthRange d = fit_depth_range(p);
  EXPECT_DOUBLE_EQ(d.z_near, 2.5e-6);
}

}  // namespace
}  // namespace sphstream::runtime
