#include "runtime/core/perspective_grid.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace sphstream::runtime {

PerspectiveGrid::PerspectiveGrid(const ViewTransform& view, double z_near, double z_far,
                                 int columns, int rows, double z_uniform)
    : columns_(columns > 0 ? columns : view.camera().width),
      rows_(rows > 0 ? rows : view.camera().height),
      z_near_(z_near),
      z_far_(z_far) {
  if (!(z_near > 0.0) || !(z_far > z_near) || !std::isfinite(z_far))
    throw std::invalid_argument("perspective grid: need 0 < near < far");
  tan_y_ = view.tan_half_fov_y();
  tan_x_ = tan_y_ * view.aspect();
  kappa_ = 2.0 * tan_y_ / rows_;
  if (!(kappa_ < 2.0)) throw std::invalid_argument("perspective grid: field of view too wide");
  ratio_ = (2.0 + kappa_) / (2.0 - kappa_);
  log_ratio_ = std::log(ratio_);
  z_uniform_ = std::clamp(z_uniform, z_near, z_far);
  if (z_uniform_ > z_near) {
    delta_ = z_uniform_ * log_ratio_;
    k_uniform_ = (z_uniform_ - z_near) / delta_;
  }
  // Smallest count with z_{slices-1} >= z_far; the 1e-9 keeps an exact power from adding a slice.
  slices_ = int(std::ceil(slice_of_depth(z_far) - 1e-9)) + 1;
  if (slices_ < 2) slices_ = 2;
}

double PerspectiveGrid::u(double i) const { return (2.0 * (i + 0.5) / columns_ - 1.0) * tan_x_; }
double PerspectiveGrid::v(double j) const { return (1.0 - 2.0 * (j + 0.5) / rows_) * tan_y_; }
double PerspectiveGrid::slice_depth(double k) const {
  if (k <= k_uniform_ && delta_ > 0.0) return z_near_ + delta_ * k;
  return z_uniform_ * std::exp((k - k_uniform_) * log_ratio_);
}

double PerspectiveGrid::slice_of_depth(double z) const {
  if (z <= z_uniform_ && delta_ > 0.0) return (z - z_near_) / delta_;
  return k_uniform_ + std::log(z / z_uniform_) / log_ratio_;
}

double PerspectiveGrid::depth_derivative(double k) const {
  if (k <= k_uniform_ && delta_ > 0.0) return delta_;
  return slice_depth(k) * log_ratio_;
}

glm::dvec3 PerspectiveGrid::vertex(double i, double j, double k) const {
  const double z = slice_depth(k);
  return {u(i) * z, v(j) * z, z};
}

glm::dvec3 PerspectiveGrid::index_of(const glm::dvec3& p) const {
  const double i = (p.x / p.z / tan_x_ + 1.0) * 0.5 * columns_ - 0.5;
  const double j = (1.0 - p.y / p.z / tan_y_) * 0.5 * rows_ - 0.5;
  return {i, j, slice_of_depth(p.z)};
}

glm::dmat3 PerspectiveGrid::jacobian(double i, double j, double k) const {
  const double z = slice_depth(k);
  const double du = 2.0 * tan_x_ / columns_;  // ∂u/∂i
  const double dv = -2.0 * tan_y_ / rows_;    // ∂v/∂j
  const double dz = depth_derivative(k);      // ∂z/∂k
  // glm is column-major: mat[c] is column c.
  return glm::dmat3(glm::dvec3(du * z, 0.0, 0.0), glm::dvec3(0.0, dv * z, 0.0),
                    glm::dvec3(u(i) * dz, v(j) * dz, dz));
}

double PerspectiveGrid::segment_length(int i, int j, int k) const {
  const double dz = slice_depth(k + 1) - slice_depth(k);
  const double a = u(i), b = v(j);
  return dz * std::sqrt(a * a + b * b + 1.0);
}

}  // namespace sphstream::runtime
