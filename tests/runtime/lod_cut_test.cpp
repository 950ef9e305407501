// The LOD cut in a periodic box: a node whose grown cell crosses both faces of an axis (the root,
// or any node with a large scale) has two images along it, and each must be tested. With room
// for only one image per axis the second overwrote the next axis' list (a stack overflow under
// ASan; in a Release build the −L image was silently never tested).
#include <gtest/gtest.h>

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

}  // namespace
}  // namespace sphstream::runtime
