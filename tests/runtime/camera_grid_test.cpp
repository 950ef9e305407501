// Camera (camera.h) and perspective grid (perspective_grid.h): round trips between pixels, rays,
// vertices and indices; the slice law; the Jacobian against finite differences.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "runtime/core/camera.h"
#include "runtime/core/perspective_grid.h"

namespace sphstream::runtime {
namespace {

Camera oblique_camera() {
  Camera c;
  c.eye = {1e9 + 3.0, -2.0, 4.0};  // large offset: the transform must stay camera-relative
  c.look_at = {1e9, 0.5, -1.0};
  c.up = {0.1, 1.0, 0.2};
  c.fov_y_deg = 50.0;
  c.width = 160;
  c.height = 90;
  return c;
}

TEST(Camera, ProjectInvertsPixelRay) {
  const ViewTransform view(oblique_camera());
  for (double i : {0.0, 17.0, 79.5, 159.0})
    for (double j : {0.0, 44.0, 89.0})
      for (double z : {0.01, 3.0, 1e6}) {
        const glm::dvec2 px = view.project(z * view.pixel_ray(i, j));
        // Pixel centres sit at integer + 0.5.
        EXPECT_NEAR(px.x, i + 0.5, 1e-9);
        EXPECT_NEAR(px.y, j + 0.5, 1e-9);
      }
}

TEST(Camera, ViewAxesAreOrthonormalAndDepthPositive) {
  const Camera cam = oblique_camera();
  const ViewTransform view(cam);
  EXPECT_NEAR(glm::dot(view.right(), view.up()), 0.0, 1e-15);
  EXPECT_NEAR(glm::dot(view.right(), view.forward()), 0.0, 1e-15);
  EXPECT_NEAR(glm::length(view.up()), 1.0, 1e-15);
  const glm::dvec3 v = view.to_view(cam.look_at);
  EXPECT_NEAR(v.x, 0.0, 1e-6);  // 1e9 offsets: positions keep ~1e-7 absolute
  EXPECT_NEAR(v.y, 0.0, 1e-6);
  EXPECT_NEAR(v.z, glm::length(cam.look_at - cam.eye), 1e-6);
  // Top rows look up, left columns look left.
  EXPECT_GT(view.pixel_ray(0, 0).y, 0.0);
  EXPECT_LT(view.pixel_ray(0, 0).x, 0.0);
}

TEST(Camera, RejectsDegenerateCameras) {
  Camera c = oblique_camera();
  c.look_at = c.eye;
  EXPECT_THROW(ViewTransform{c}, std::invalid_argument);
  c = oblique_camera();
  c.up = c.look_at - c.eye;
  EXPECT_THROW(ViewTransform{c}, std::invalid_argument);
  c = oblique_camera();
  c.fov_y_deg = 180.0;
  EXPECT_THROW(ViewTransform{c}, std::invalid_argument);
}

TEST(PerspectiveGrid, VertexAndIndexRoundTrip) {
  const ViewTransform view(oblique_camera());
  const PerspectiveGrid grid(view, 0.5, 40.0);
  for (double i : {0.0, 3.25, 159.0})
    for (double j : {0.0, 50.5, 89.0})
      for (double k : {0.0, 11.75, double(grid.slices() - 1)}) {
        const glm::dvec3 idx = grid.index_of(grid.vertex(i, j, k));
        EXPECT_NEAR(idx.x, i, 1e-9);
        EXPECT_NEAR(idx.y, j, 1e-9);
        EXPECT_NEAR(idx.z, k, 1e-9);
      }
  // Grid columns are the camera's pixel rays.
  const glm::dvec3 v = grid.vertex(12, 34, 5);
  const glm::dvec3 r = grid.slice_depth(5) * view.pixel_ray(12, 34);
  EXPECT_NEAR(glm::length(v - r), 0.0, 1e-12);
}

TEST(PerspectiveGrid, SliceLawAndCount) {
  const ViewTransform view(oblique_camera());
  const double near = 0.5, far = 40.0;
  const PerspectiveGrid grid(view, near, far);
  const double kappa = 2.0 * std::tan(0.5 * 50.0 * std::numbers::pi / 180.0) / 90.0;
  EXPECT_NEAR(grid.kappa(), kappa, 1e-15);
  const double rho = (2.0 + kappa) / (2.0 - kappa);
  for (int k = 0; k + 1 < grid.slices(); ++k)
    EXPECT_NEAR(grid.slice_depth(k + 1) / grid.slice_depth(k), rho, 1e-12);
  EXPECT_DOUBLE_EQ(grid.slice_depth(0), near);
  // The smallest count that reaches far.
  EXPECT_GE(grid.slice_depth(grid.slices() - 1), far * (1 - 1e-12));
  EXPECT_LT(grid.slice_depth(grid.slices() - 2), far);
  EXPECT_EQ(grid.slices(), int(std::ceil(std::log(far / near) / std::log(rho))) + 1);
  // Cells as deep as they are wide on the central ray: Δz ≈ κ z.
  const int k = grid.slices() / 2;
  EXPECT_NEAR((grid.slice_depth(k + 0.5) - grid.slice_depth(k - 0.5)) / grid.slice_depth(k), kappa,
              1e-4 * kappa);
  EXPECT_NEAR(grid.segment_length(3, 7, 10),
              glm::length(grid.vertex(3, 7, 11) - grid.vertex(3, 7, 10)), 1e-12);
}

// Central differences with step 1e-4 in index space: truncation ~1e-8·|∂³vertex|, tiny here.
TEST(PerspectiveGrid, JacobianMatchesFiniteDifferences) {
  const ViewTransform view(oblique_camera());
  const PerspectiveGrid grid(view, 0.5, 40.0, 80, 45);
  const double step = 1e-4;
  for (const glm::dvec3 at : {glm::dvec3(0, 0, 0), glm::dvec3(40.3, 11.2, 20.5),
                              glm::dvec3(79, 44, grid.slices() - 1.0)}) {
    const glm::dmat3 J = grid.jacobian(at.x, at.y, at.z);
    for (int c = 0; c < 3; ++c) {
      glm::dvec3 e(0.0);
      e[c] = step;
      const glm::dvec3 a = at + e, b = at - e;
      const glm::dvec3 fd =
          (grid.vertex(a.x, a.y, a.z) - grid.vertex(b.x, b.y, b.z)) / (2.0 * step);
      EXPECT_NEAR(glm::length(J[c] - fd), 0.0, 1e-7 * (1.0 + glm::length(fd))) << c;
    }
  }
}

}  // namespace
}  // namespace sphstream::runtime

namespace sphstream::runtime {
namespace {

// The evenly spaced zone near the eye (perspective_grid.h): spacing δ = z_u ln ρ up to z_u, the
// geometric law beyond, continuous in depth and in ∂z/∂k at z_u, inverse and Jacobian exact.
TEST(PerspectiveGrid, EvenlySpacedZoneNearTheEye) {
  Camera c;
  c.eye = {0, 0, 0};
  c.look_at = {0, 0, -1};
  c.width = 64;
  c.height = 48;
  const ViewTransform view(c);
  const double near = 1e-5, far = 30.0, zu = 2.0;
  const PerspectiveGrid grid(view, near, far, 0, 0, zu);
  const double lr = std::log(grid.ratio()), delta = zu * lr;
  EXPECT_DOUBLE_EQ(grid.uniform_spacing(), delta);
  const double ku = (zu - near) / delta;
  for (int k = 0; k + 1 < int(ku); ++k)
    EXPECT_NEAR(grid.slice_depth(k + 1) - grid.slice_depth(k), delta, 1e-12 * zu);
  EXPECT_NEAR(grid.slice_depth(ku), zu, 1e-12 * zu);
  EXPECT_NEAR(grid.depth_derivative(ku - 1e-9), grid.depth_derivative(ku + 1e-9), 1e-7 * delta);
  EXPECT_NEAR(grid.slice_depth(ku + 3.0) / grid.slice_depth(ku + 2.0), grid.ratio(), 1e-12);
  // Slices: the zone's (z_u − near)/δ plus the geometric ln(far/z_u)/ln ρ.
  EXPECT_EQ(grid.slices(), int(std::ceil(ku + std::log(far / zu) / lr - 1e-9)) + 1);
  EXPECT_GE(grid.slice_depth(grid.slices() - 1), far * (1 - 1e-12));
  for (double k : {0.0, 0.5 * ku, ku, ku + 7.25, double(grid.slices() - 1)}) {
    EXPECT_NEAR(grid.slice_of_depth(grid.slice_depth(k)), k, 1e-9);
    // ∂vertex/∂k against a central difference.
    const double e = 1e-5;
    const glm::dvec3 fd = (grid.vertex(10, 20, k + e) - grid.vertex(10, 20, k - e)) / (2 * e);
    const glm::dvec3 jk = grid.jacobian(10, 20, k)[2];
    if (std::abs(k - ku) > 2 * e) {
      EXPECT_NEAR(glm::length(fd - jk), 0.0, 1e-6 * glm::length(jk));
    }
  }
  // Without a zone (z_u <= near) the grid is the geometric one.
  const PerspectiveGrid plain(view, near, far), none(view, near, far, 0, 0, near / 2);
  EXPECT_EQ(plain.slices(), none.slices());
  EXPECT_DOUBLE_EQ(plain.slice_depth(17.5), none.slice_depth(17.5));
}

}  // namespace
}  // namespace sphstream::runtime
