// WorldParticles: a frame's particles as their batches hold them, in world space, with what
// make_view_particles (view_particles.h) would do to each — the periodic copy's shift, the view
// transform, the frustum and box culling — done by whoever reads them, a block at a time.
//
// The column mode's depth fit and preparation (column_splats.h) read the batches so, each pass
// paying a view transform, where a ViewParticles copy cost 40 bytes a particle of fresh memory
// and a pass of its own: at 4·10⁶ particles 138 MB and ~0.07 s of a 0.6 s command, half of it
// the kernel zeroing the new pages (bench/results/column_cpu.md). Only the column density of the
// density field reads them so (q = m, no density, no weights w): `applies`. The passes read
// either source through the same two calls, chunks() and load_block(), so they are written once
// (ViewParticleArrays below adapts a ViewParticles).
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include <glm/glm.hpp>

#include "formats/particle_batch.h"
#include "formats/particle_columns.h"
#include "runtime/core/camera.h"
#include "runtime/core/periodic.h"
#include "runtime/core/view_particles.h"

namespace sphstream::runtime {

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
  // Without branches (`&` of the five tests), so that loops over blocks of particles vectorise.
  bool meets(double x, double y, double z, double radius) const {
    return !(z + radius <= 0.0) & !((x - tx_ * z) * nx_ > radius) &
           !((-x - tx_ * z) * nx_ > radius) & !((y - ty_ * z) * ny_ > radius) &
           !((-y - ty_ * z) * ny_ > radius);
  }
  bool meets(const glm::dvec3& p, double radius) const { return meets(p.x, p.y, p.z, radius); }

 private:
  double ty_, tx_, nx_, ny_;
};

// Up to kViewBlock consecutive particles of a chunk in view space, as arrays: the column
// preparation (column_splats.cpp) and the depth fit read their sources so, in loops the compiler
// vectorises; particle by particle, the typed loads, the view transform and the frustum test had
// cost ~80 ns a particle on these machines, most of a 4·10⁶-particle frame's preparation.
inline constexpr std::size_t kViewBlock = 64;
struct ViewBlock {
  std::size_t n = 0;  // particles held
  // View-space position, smoothing length as read, numerator weight q.
  double x[kViewBlock], y[kViewBlock], z[kViewBlock], h[kViewBlock], q[kViewBlock];
  bool in[kViewBlock];  // the support meets the frustum (and not wholly outside the box)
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
  // Particles i … i + n − 1 of chunk c, n = min(kViewBlock, c.end − i), in view space as
  // make_view_particles makes them (the periodic copy's shift, the view transform), and whether
  // each one's support meets the frustum and does not lie wholly outside the periodic box.
  void load_block(const ParticleChunk& c, std::size_t i, ViewBlock& out) const;
  const ClipBox& clip() const { return clip_; }
  const ViewTransform& view() const { return view_; }
  // Particles whose support meets the frustum (and the box): set by fit_depth_range.
  std::size_t in_view = 0;

  // The parts one by one, for a renderer that keeps them resident on its device.
  std::size_t parts() const { return parts_.size(); }
  const formats::ParticleColumns& part(std::size_t k) const { return parts_[k]; }
  glm::dvec3 shift(std::size_t part) const {
    return shifts_.empty() ? glm::dvec3(0.0) : shifts_[part];
  }
  // One key per part, naming its particles for as long as their source lives (a store's node,
  // a snapshot's part: SourceFrame::keys), or none: what a device cache of parts is keyed by.
  // Parts of the same key hold the same particles (a tiled box's copies differ in their shift).
  void set_keys(std::vector<std::uint64_t> keys);
  const std::vector<std::uint64_t>& keys() const { return keys_; }

 private:
  std::vector<formats::ParticleColumns> parts_;
  std::vector<std::uint64_t> keys_;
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
  void load_block(const ParticleChunk& c, std::size_t i, ViewBlock& out) const;
  const ClipBox& clip() const { return p_.clip; }

 private:
  const ViewParticles& p_;
};

// fit_depth_range (view_particles.h) of the particles in view, the same figures as for their
// ViewParticles; sets w.in_view.
DepthRange fit_depth_range(WorldParticles& w, double near_floor_ratio = 1e-6, double kappa = 0.0,
                           double min_h_cells = 0.0, bool uniform_slices = true);

}  // namespace sphstream::runtime
