#include "runtime/core/camera.h"

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace sphstream::runtime {

ViewTransform::ViewTransform(const Camera& camera) : camera_(camera) {
  if (camera.width <= 0 || camera.height <= 0)
    throw std::invalid_argument("camera: image size must be positive");
  if (!(camera.fov_y_deg > 0.0 && camera.fov_y_deg < 180.0))
    throw std::invalid_argument("camera: --fov must lie in (0, 180) degrees");
  const glm::dvec3 dir = camera.look_at - camera.eye;
  if (!(glm::length(dir) > 0.0)) throw std::invalid_argument("camera: eye equals look-at");
  forward_ = glm::normalize(dir);
  const glm::dvec3 r = glm::cross(forward_, camera.up);
  if (!(glm::length(r) > 1e-12 * glm::length(camera.up)))
    throw std::invalid_argument("camera: up is parallel to the viewing direction");
  right_ = glm::normalize(r);
  up_ = glm::cross(right_, forward_);
  tan_half_y_ = std::tan(0.5 * camera.fov_y_deg * std::numbers::pi / 180.0);
}

glm::dvec3 ViewTransform::pixel_ray(double i, double j) const {
  const double W = camera_.width, H = camera_.height;
  return {(2.0 * (i + 0.5) / W - 1.0) * tan_half_y_ * aspect(),
          (1.0 - 2.0 * (j + 0.5) / H) * tan_half_y_, 1.0};
}

glm::dvec2 ViewTransform::project(const glm::dvec3& v) const {
  const double W = camera_.width, H = camera_.height;
  const double u = v.x / v.z / (tan_half_y_ * aspect());
  const double w = v.y / v.z / tan_half_y_;
  return {0.5 * (u + 1.0) * W, 0.5 * (1.0 - w) * H};
}

}  // namespace sphstream::runtime
