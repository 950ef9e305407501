// PerspectiveGrid: the view-space discretisation of the frustum (Fraedrich et al. 2010, §3).
//
// columns × rows vertex columns, one per pixel ray of a columns × rows image of the camera (the
// image resolution or a fraction of it); vertex (i, j, k) lies on the ray through the centre of
// column (i, j) at depth z_k:
//     vertex(i, j, k) = z_k · (u_i, v_j, 1),
//     u_i = (2(i+½)/columns − 1)·tan(θ/2)·aspect,   v_j = (1 − 2(j+½)/rows)·tan(θ/2)
// (row 0 at the top, as in the image). The lateral cell size at depth z is κz with
// κ = 2 tan(θ/2)/rows, and slice depths grow geometrically so that cells are as deep as wide:
//     z_{k+1} = z_k · (2 + κ)/(2 − κ)  ⇒  z_k = z_near · ρ^k,   ρ = (2 + κ)/(2 − κ).
// Slices run k = 0 … slices()−1 with z_0 = z_near and z_{slices−1} >= z_far.
//
// A camera inside the data (supports around the eye) makes z_near tiny, and a geometric grid
// would spend ln(z_far/z_near)/ln ρ slices on the first units of depth, far finer in depth than
// the smoothing lengths there. With z_uniform > z_near, slices are evenly spaced by
// δ = z_uniform·ln ρ from z_near up to z_uniform and geometric beyond (the spacing is continuous
// at z_uniform):
//     z(k) = z_near + δ k  (k <= k_u = (z_uniform − z_near)/δ),   z(k) = z_uniform ρ^(k − k_u)
// fit_depth_range() chooses z_uniform so that δ is a quarter of the smallest smoothing length
// in that zone; the uniform part then has fewer than 1/ln ρ slices, whatever z_near is.
//
// The grid is never held whole: it is processed in slabs of `slab_slices` slices, front to back.
// Slab s covers slices [s·S, min((s+1)·S, slices)) — consecutive slabs share no slice; the
// compositing segment between the last slice of one slab and the first of the next belongs to the
// later slab.
#pragma once

#include <glm/glm.hpp>

#include "runtime/core/camera.h"

namespace sphstream::runtime {

class PerspectiveGrid {
 public:
  // z_near > 0, z_far > z_near. columns/rows default to the camera's image size.
  PerspectiveGrid(const ViewTransform& view, double z_near, double z_far, int columns = 0,
                  int rows = 0, double z_uniform = 0.0);

  int columns() const { return columns_; }
  int rows() const { return rows_; }
  int slices() const { return slices_; }
  double z_near() const { return z_near_; }
  double z_far() const { return z_far_; }
  double kappa() const { return kappa_; }
  double ratio() const { return ratio_; }            // ρ = z_{k+1}/z_k in the geometric part
  double z_uniform() const { return z_uniform_; }    // end of the evenly spaced part (z_near: none)
  double uniform_spacing() const { return delta_; }  // δ

  double u(double i) const;  // column centre direction, continuous in i
  double v(double j) const;
  double slice_depth(double k) const;       // z(k) above, continuous in k
  double slice_of_depth(double z) const;    // its inverse
  double depth_derivative(double k) const;  // ∂z/∂k: δ, or z ln ρ in the geometric part

  // View-space position of vertex (i, j, k); continuous indices allowed.
  glm::dvec3 vertex(double i, double j, double k) const;
  // Continuous index (i, j, k) of a view-space point with z > 0 (inverse of vertex()).
  glm::dvec3 index_of(const glm::dvec3& view) const;
  // Jacobian ∂vertex/∂(i, j, k) at (i, j, k): columns are the view-space vectors one index step
  // moves along i, j and k. Gradients taken by differences in index space map to view space as
  // ∇_view f = J^{-T} ∇_index f ("perspectively correct gradients").
  glm::dmat3 jacobian(double i, double j, double k) const;

  // Distance along the ray of column (i, j) between slices k and k+1.
  double segment_length(int i, int j, int k) const;

  // Slabs of `slab_slices` slices, front to back.
  int slab_count(int slab_slices) const { return (slices_ + slab_slices - 1) / slab_slices; }

 private:
  int columns_, rows_, slices_;
  double z_near_, z_far_, kappa_, ratio_, log_ratio_;
  double z_uniform_, delta_ = 0.0, k_uniform_ = 0.0;
  double tan_x_, tan_y_;
};

}  // namespace sphstream::runtime
