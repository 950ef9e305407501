// The LOD cut in a periodic box: a node whose grown cell crosses both faces of an axis (the root,
// or any node with a large scale) has two images along it, and each must be tested. With room
// for only one image per axis the second overwrote the next axis' list (a stack overflow under
// ASan; in a Release build the −L image was silently never tested).
#include <gtest/gtest.h>

#include <cmath>
#include <utility>

#include "runtime/core/lod_cut.h"

namespace sphstream::runtime {
namespace {

// A store of one leaf: the unit box's root cell, scale 0.1 (grown cell [−0.2, 1.2]³).
std::vector<formats::NodeRecord> one_leaf() {
  formats::NodeRecord root;
  root.lo = {0.0, 0.0, 0.0};
  root.hi = {1.0, 1.0, 1.0};
  root.flags = 1;
  root.count = root.subtree_count = 10;
  root.scale = 0.1;
  root.mass = 1.0;
  return {root};
}

// A narrow camera looking at `target` from 0.5 away along `side` (an axis other than the one
// the target lies outside the box on, so the frustum stays clear of the cell itself).
ViewTransform narrow_view(const glm::dvec3& target, const glm::dvec3& side) {
  Camera cam;
  cam.look_at = target;
  cam.eye = target + 0.5 * side;
  cam.fov_y_deg = 2.0;
  cam.width = cam.height = 8;
  return ViewTransform(cam);
}

TEST(LodCut, NodeCrossingBothFacesIsSeenThroughEachImage) {
  const PeriodicBox box{glm::dvec3(0.0), 1.0};
  // (−0.5, 0.5, 0.5) is inside only the −L image along x, (1.5, 0.5, 0.5) only the +L one;
  // likewise along z, the last axis (whose overflow ran past the array).
  const glm::dvec3 along_x(1.0, 0.0, 0.0), along_z(0.0, 0.0, 1.0);
  const std::pair<glm::dvec3, glm::dvec3> views[] = {{{-0.5, 0.5, 0.5}, along_z},
                                                     {{1.5, 0.5, 0.5}, along_z},
                                                     {{0.5, 0.5, -0.5}, along_x},
                                                     {{0.5, 0.5, 1.5}, along_x}};
  for (const auto& [target, side] : views) {
    const auto cut = lod_cut(one_leaf(), narrow_view(target, side), 1.0, nullptr, box);
    EXPECT_EQ(cut.size(), 1u) << "looking at " << target.x << " " << target.y << " " << target.z;
  }
  // Without the box the node is not in those views.
  EXPECT_TRUE(lod_cut(one_leaf(), narrow_view({-0.5, 0.5, 0.5}, along_z), 1.0).empty());
  EXPECT_TRUE(lod_cut(one_leaf(), narrow_view({0.5, 0.5, 1.5}, along_x), 1.0).empty());
}

// The cut's displacement in pixels (lod_cut.h): D over κ·z at the cell centre's depth,
// mass-weighted RMS over the nodes, leaves adding mass but no displacement; a node shifted (a
// tiled copy) is seen at the shifted depth; a stand-in around the eye at half its side.
TEST(LodCut, DisplacementIsTheMassWeightedRmsInPixels) {
  Camera cam;
  cam.eye = {0.0, 0.0, -10.0};
  cam.look_at = {0.0, 0.0, 0.0};
  cam.fov_y_deg = 50.0;
  cam.width = cam.height = 512;
  const ViewTransform view(cam);
  const double kappa = 2.0 * std::tan(glm::radians(25.0)) / 512.0;
  formats::NodeRecord coarse;
  coarse.lo = {-0.5, -0.5, -0.5};
  coarse.hi = {0.5, 0.5, 0.5};
  coarse.mass = 2.0;
  coarse.displacement = 0.01;
  formats::NodeRecord leaf = one_leaf()[0];  // mass 1, centre depth 10.5
  CutDisplacement d;
  EXPECT_EQ(d.rms(), 0.0);
  d.add(coarse, view);
  d.add(leaf, view);
  const double delta = 0.01 / (kappa * 10.0);
  EXPECT_NEAR(d.max_delta, delta, 1e-12 * delta);
  EXPECT_NEAR(d.rms(), delta * std::sqrt(2.0 / 3.0), 1e-12 * delta);
  EXPECT_DOUBLE_EQ(d.coarse_fraction(), 2.0 / 3.0);

  CutDisplacement far;
  far.add(coarse, view, glm::dvec3(0.0, 0.0, 10.0));  // depth 20
  EXPECT_NEAR(far.rms(), 0.5 * delta, 1e-12 * delta);

  CutDisplacement around;  // the eye inside the cell: depth taken as half its side, 0.5
  formats::NodeRecord big = coarse;
  big.lo = {-20.0, -20.0, -20.0};
  big.hi = {20.0, 20.0, 20.0};  // centre depth 10 < half side 20
  around.add(big, view);
  EXPECT_NEAR(around.rms(), 0.01 / (kappa * 20.0), 1e-12 * delta);
}

}  // namespace
}  // namespace sphstream::runtime
