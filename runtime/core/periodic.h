// Periodic boxes (cosmological runs): the field inside the box [lo, lo + L)³ is the sum over all
// periodic images of every particle, and nothing lies outside the box.
//
// Two parts, so that every renderer gets it right by the same rule:
// - periodic_images(): copies, shifted by ±L along the axes, of the particles whose support
//   (radius 2h) crosses a face; with them the SPH sum at any point inside the box is the
//   periodic one (supports are < L/2 across, so one image per axis and sign suffices).
// - ClipBox (in ViewParticles): the box in view space. Renderers take the field as zero outside
//   it: the column mode integrates each kernel only over the part of the ray inside the box (exact
//   partial line integrals), the volume modes zero the grid vertices outside it.
// Each particle's mass then appears once, wrapped: the image of the box conserves Σ m.
#pragma once

#include <span>
#include <vector>

#include <glm/glm.hpp>

#include "formats/particle_batch.h"
#include "runtime/core/camera.h"

namespace sphstream::runtime {

struct PeriodicBox {
  glm::dvec3 lo{0.0};
  double size = 0.0;  // L; 0 = not periodic
  bool enabled() const { return size > 0.0; }
};

// The box a snapshot's BoxSize describes, from where its particles are: [0, L)³ (GADGET) when
// they lie in it, [−L/2, L/2)³ (Phantom/SPLASH) when they lie in that; otherwise not periodic
// (size 0): the header's BoxSize then does not describe these positions.
PeriodicBox locate_periodic_box(double box_size, const glm::dvec3& data_lo,
                                const glm::dvec3& data_hi);

// Images of the particles of `parts` whose support crosses a face of `box`, every column
// copied. Throws std::invalid_argument when a support is wider than L/2 (images of images).
formats::ParticleBatch periodic_images(std::span<const formats::ParticleBatch* const> parts,
                                       const PeriodicBox& box);

// The box in view space: origin (the view-space position of box.lo), the view-space directions
// of the world axes, and the side.
struct ClipBox {
  bool enabled = false;
  glm::dvec3 origin{0.0};
  glm::dvec3 axis[3] = {glm::dvec3(1, 0, 0), glm::dvec3(0, 1, 0), glm::dvec3(0, 0, 1)};
  double size = 0.0;

  // Box coordinates (0..L inside) of a view-space point.
  glm::dvec3 local(const glm::dvec3& v) const {
    const glm::dvec3 d = v - origin;
    return {glm::dot(d, axis[0]), glm::dot(d, axis[1]), glm::dot(d, axis[2])};
  }
  bool contains(const glm::dvec3& v) const;
  // The ray t·dir (t >= 0, |dir| = 1) inside the box: [t0, t1], empty when t1 <= t0.
  void ray_interval(const glm::dvec3& dir, double& t0, double& t1) const;
  // Whether the sphere of `radius` about view-space point v reaches outside the box, and
  // whether it lies wholly outside it.
  bool crosses(const glm::dvec3& v, double radius) const;
  bool outside(const glm::dvec3& v, double radius) const;
};

ClipBox clip_box(const PeriodicBox& box, const ViewTransform& view);

// `--periodic tile`: the periodic continuation of the box, as a camera inside a cosmological
// volume sees it. The lattice vectors v = (i, j, k)·L of the copies whose cube, grown by
// `reach` (the largest support radius), meets the frustum within `far` of the eye.
std::vector<glm::dvec3> visible_box_copies(const PeriodicBox& box, const ViewTransform& view,
                                           double far, double reach);

}  // namespace sphstream::runtime
