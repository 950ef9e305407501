// WorldParticles: a frame's particles as their batches hold them, in world space, with what
// make_view_particles (view_particles.h) would do to each — the periodic copy's shift, the view
// transform, the frustum and box culling — done by whoever reads them, particle by particle.
//
// The column mode's preparation (column_splats.h) makes two passes over the particles anyway;
// reading the batches in both costs a view transform each, where a ViewParticles copy cost 40
// bytes a particle of fresh memory and a pass of its own: at 4·10⁶ particles 138 MB and ~0.07 s
// of a 0.6 s command, half of it the kernel zeroing the new pages (bench/results/column_cpu.md).
// Only the column density of the density field reads them so (q = m, no density, no weights w):
// `applies`. The passes read either source through the same two calls, chunks() and load(), so
// they are written once (ViewParticleArrays below adapts a ViewParticles).
#pragma once

#include <cmath>
#include <cstddef>
#include <optional>
#include <span>
#include <vector>

#include <glm/glm.hpp>

#include "formats/particle_batch.h"
#include "formats/particle_columns.h"
#include "runtime/core/camera.h"
#include "runtime/core/periodic.h"
#include "runtime/core/view_particles.h"

namespace sphstream::runtime {

// One particle in view space: position, smoothing length as read, numerator weight q.
struct ViewParticle {
  double x, y, z, h, q;
};

// Particles [begin, end) of one part; `first` is the index of `begin` among all the parts'
// particles (culled ones included), for arrays kept per particle.
struct ParticleChunk {
  std::size_t part, begin, end, first;
};

// Whether a support sphere meets the view frustum: the four side planes (signed distances,
// positive outside) and the z = 0 plane. Normals made once per frame.
class FrustumTest {
 public:
  explicit FrustumTest(const ViewTransform& view)
      : ty_(view.tan_half_fov_y()),
        tx_(ty_ * view.aspect()),
        nx_(1.0 / std::sqrt(1.0 + tx_ * tx_)),
        ny_(1.0 / std::sqrt(1.0 + ty_ * ty_)) {}
  bool meets(const glm::dvec3& p, double radius) const {
    if (p.z + radius <= 0.0) return false;
    if ((p.x - tx_ * p.z) * nx_ > radius) return false;
    if ((-p.x - tx_ * p.z) * nx_ > radius) return false;
    if ((p.y - ty_ * p.z) * ny_ > radius) return false;
    if ((-p.y - ty_ * p.z) * ny_ > radius) return false;
    return true;
  }

 private:
  double ty_, tx_, nx_, ny_;
};

class WorldParticles {
 public:
  // Whether a frame of `field` can be read so: the density field without normalisation, whose
  // weight is the mass.
  static bool applies(const FieldSpec& field) { return field.is_density() && !field.normalize; }

  // `shifts`: empty, or one world-space vector per part (the tiling's box copies).
  WorldParticles(std::span<const formats::ParticleBatch* const> parts, const ViewTransform& view,
                 const ClipBox& clip = {}, std::span<const glm::dvec3> shifts = {});
  // Parts read where they lie (particle_columns.h), which must outlive this.
  WorldParticles(std::vector<formats::ParticleColumns> parts, const ViewTransform& view,
                 const ClipBox& clip = {}, std::span<const glm::dvec3> shifts = {});

  // The parts' particles in chunks of at most max_size, in the parts' order.
  std::vector<ParticleChunk> chunks(std::size_t max_size) const;
  std::size_t size() const { return size_; }  // all the parts' particles, culled or not
  // Particle i of chunk c in view space, as make_view_particles makes it.
  ViewParticle at(const ParticleChunk& c, std::size_t i) const {
    const Part& part = parts_[c.part];
    if (part.dense) {  // a batch's columns: plain loads (the typed ones cost prepare 8 %)
      const Dense& d = *part.dense;
      const glm::dvec3 pv = view_.to_view(glm::dvec3(d.x[i], d.y[i], d.z[i]) + shift(c.part));
      return {pv.x, pv.y, pv.z, d.h[i], d.mass[i]};
    }
    const formats::ParticleColumns& b = part.columns;
    const glm::dvec3 pv = view_.to_view(glm::dvec3(b.x[i], b.y[i], b.z[i]) + shift(c.part));
    return {pv.x, pv.y, pv.z, b.h[i], b.mass[i]};
  }
  // at(c, i); false when its support misses the frustum or lies wholly outside the periodic box.
  bool load(const ParticleChunk& c, std::size_t i, ViewParticle& out) const {
    out = at(c, i);
    const glm::dvec3 pv(out.x, out.y, out.z);
    const double radius = 2.0 * out.h;
    return frustum_.meets(pv, radius) && !(clip_.enabled && clip_.outside(pv, radius));
  }
  const ClipBox& clip() const { return clip_; }
  // Particles whose support meets the frustum (and the box): set by fit_depth_range.
  std::size_t in_view = 0;

 private:
  glm::dvec3 shift(std::size_t part) const {
    return shifts_.empty() ? glm::dvec3(0.0) : shifts_[part];
  }
  struct Dense {
    const double *x, *y, *z, *h, *mass;
  };
  struct Part {
    formats::ParticleColumns columns;
    std::optional<Dense> dense;  // set when every column is a plain double array
  };
  std::vector<Part> parts_;
  std::vector<glm::dvec3> shifts_;
  ViewTransform view_;
  FrustumTest frustum_;
  ClipBox clip_;
  std::size_t size_ = 0;
};

// A ViewParticles read through the same calls (all its particles are in view).
class ViewParticleArrays {
 public:
  explicit ViewParticleArrays(const ViewParticles& p) : p_(p) {}
  std::vector<ParticleChunk> chunks(std::size_t max_size) const;
  std::size_t size() const { return p_.size(); }
  ViewParticle at(const ParticleChunk&, std::size_t i) const {
    return {p_.x[i], p_.y[i], p_.z[i], p_.h[i], p_.q[i]};
  }
  bool load(const ParticleChunk& c, std::size_t i, ViewParticle& out) const {
    out = at(c, i);
    return true;
  }
  const ClipBox& clip() const { return p_.clip; }

 private:
  const ViewParticles& p_;
};

// fit_depth_range (view_particles.h) of the particles in view, the same figures as for their
// ViewParticles; sets w.in_view.
DepthRange fit_depth_range(WorldParticles& w, double near_floor_ratio = 1e-6, double kappa = 0.0,
                           double min_h_cells = 0.0, bool uniform_slices = true);

}  // namespace sphstream::runtime
