// Camera and the world → view transform.
//
// View space (used everywhere after this point): origin at the eye, x to the right, y up, z the
// depth along the viewing direction (positive in front of the camera). This is left-handed; it
// is chosen so that depth, the perspective grid's slice coordinate, is a positive number.
// The transform is evaluated in double and only its camera-relative result is ever narrowed to
// float, so coordinates offset by 1e9 keep their precision.
//
// Pixel (col i, row j), row 0 at the top, looks along the ray through the centre of the pixel:
//   d(i, j) = ( (2(i+½)/W − 1)·tan(θ/2)·W/H,  (1 − 2(j+½)/H)·tan(θ/2),  1 )   (θ vertical fov)
// i.e. the ray's point at depth z is z·d(i, j).
#pragma once

#include <glm/glm.hpp>

namespace sphstream::runtime {

struct Camera {
  glm::dvec3 eye{0.0, 0.0, 5.0};
  glm::dvec3 look_at{0.0, 0.0, 0.0};
  glm::dvec3 up{0.0, 1.0, 0.0};
  double fov_y_deg = 45.0;
  int width = 512;
  int height = 512;
  // Depth range; <= 0 means "fit to the data in view" (see fit_depth_range).
  double z_near = 0.0;
  double z_far = 0.0;
};

class ViewTransform {
 public:
  // Throws std::invalid_argument for a degenerate camera (eye == look_at, up ∥ view direction,
  // fov outside (0, 180), non-positive image size).
  explicit ViewTransform(const Camera& camera);

  const Camera& camera() const { return camera_; }
  // Inline: the column mode's preparation transforms every particle in each of its passes
  // (world_particles.h).
  glm::dvec3 to_view(const glm::dvec3& world) const {
    const glm::dvec3 p = world - camera_.eye;
    return {glm::dot(p, right_), glm::dot(p, up_), glm::dot(p, forward_)};
  }
  // World-space directions of the view axes.
  const glm::dvec3& right() const { return right_; }
  const glm::dvec3& up() const { return up_; }
  const glm::dvec3& forward() const { return forward_; }

  double tan_half_fov_y() const { return tan_half_y_; }
  double aspect() const { return double(camera_.width) / camera_.height; }
  // κ, a pixel's angular size: its height per unit depth at the image centre, 2 tan(θ/2) / H.
  // Level-of-detail and smoothing-length widening measure particles against it.
  double pixel_angle() const { return 2.0 * tan_half_y_ / camera_.height; }
  // Unnormalised view-space ray direction with z = 1 through pixel centre (i, j), as above.
  glm::dvec3 pixel_ray(double i, double j) const;
  // Continuous pixel coordinates (i, j) at which a view-space point projects (z > 0); pixel
  // centres sit at integer + 0.5.
  glm::dvec2 project(const glm::dvec3& view) const;

 private:
  Camera camera_;
  glm::dvec3 right_, up_, forward_;
  double tan_half_y_;
};

// Conservative frustum culling of a box given by its eight view-space corners: true when all of
// them lie beyond one side plane of the frustum (tan_x, tan_y its half-angle tangents) or behind
// the camera (z <= 0). A box it keeps may still miss the frustum near its edges.
inline bool corners_outside_frustum(const glm::dvec3 (&c)[8], double tan_x, double tan_y) {
  auto all = [&](auto beyond) {
    for (const auto& p : c)
      if (!beyond(p)) return false;
    return true;
  };
  return all([](const glm::dvec3& p) { return p.z <= 0.0; }) ||
         all([&](const glm::dvec3& p) { return p.x > tan_x * p.z; }) ||
         all([&](const glm::dvec3& p) { return -p.x > tan_x * p.z; }) ||
         all([&](const glm::dvec3& p) { return p.y > tan_y * p.z; }) ||
         all([&](const glm::dvec3& p) { return -p.y > tan_y * p.z; });
}

}  // namespace sphstream::runtime
