// WorldParticles and ViewParticleArrays (world_particles.h).
#include "runtime/core/world_particles.h"

#include <algorithm>
#include <stdexcept>
#include <utility>

#include "runtime/core/depth_fit.h"
#include "runtime/core/simd.h"

namespace sphstream::runtime {

namespace {

void split(std::size_t part, std::size_t n, std::size_t first, std::size_t max_size,
           std::vector<ParticleChunk>& out) {
  for (std::size_t i = 0; i < n; i += max_size)
    out.push_back({part, i, std::min(n, i + max_size), first + i});
}

}  // namespace

namespace {
std::vector<formats::ParticleColumns> columns_of(
    std::span<const formats::ParticleBatch* const> parts) {
  std::vector<formats::ParticleColumns> out;
  for (const formats::ParticleBatch* b : parts) out.push_back(formats::columns_of(*b));
  return out;
}
}  // namespace

WorldParticles::WorldParticles(std::span<const formats::ParticleBatch* const> parts,
                               const ViewTransform& view, const ClipBox& clip,
                               std::span<const glm::dvec3> shifts)
    : WorldParticles(columns_of(parts), view, clip, shifts) {}

WorldParticles::WorldParticles(std::vector<formats::ParticleColumns> parts,
                               const ViewTransform& view, const ClipBox& clip,
                               std::span<const glm::dvec3> shifts)
    : shifts_(shifts.begin(), shifts.end()), view_(view), frustum_(view), clip_(clip) {
  if (!shifts_.empty() && shifts_.size() != parts.size())
    throw std::invalid_argument("WorldParticles: one shift per part");
  for (formats::ParticleColumns& c : parts) {
    size_ += c.size();
    parts_.push_back(std::move(c));
  }
}

void WorldParticles::set_keys(std::vector<std::uint64_t> keys) {
  if (!keys.empty() && keys.size() != parts_.size())
    throw std::invalid_argument("WorldParticles: one key per part");
  keys_ = std::move(keys);
}

SPHSTREAM_VECTOR_CLONES
void WorldParticles::load_block(const ParticleChunk& c, std::size_t i, ViewBlock& out) const {
  const std::size_t n = std::min(kViewBlock, c.end - i);
  out.n = n;
  const formats::ParticleColumns& b = parts_[c.part];
  b.x.read(i, n, out.x);
  b.y.read(i, n, out.y);
  b.z.read(i, n, out.z);
  b.h.read(i, n, out.h);
  b.mass.read(i, n, out.q);
  // ViewTransform::to_view of the shifted position, written out so that it vectorises.
  const glm::dvec3 shift = this->shift(c.part), eye = view_.camera().eye;
  const glm::dvec3 r = view_.right(), u = view_.up(), f = view_.forward();
  for (std::size_t k = 0; k < n; ++k) {
    const double px = (out.x[k] + shift.x) - eye.x, py = (out.y[k] + shift.y) - eye.y,
                 pz = (out.z[k] + shift.z) - eye.z;
    out.x[k] = px * r.x + py * r.y + pz * r.z;
    out.y[k] = px * u.x + py * u.y + pz * u.z;
    out.z[k] = px * f.x + py * f.y + pz * f.z;
    out.in[k] = frustum_.meets(out.x[k], out.y[k], out.z[k], 2.0 * out.h[k]);
  }
  if (clip_.enabled)
    for (std::size_t k = 0; k < n; ++k)
      out.in[k] = out.in[k] && !clip_.outside({out.x[k], out.y[k], out.z[k]}, 2.0 * out.h[k]);
}

void ViewParticleArrays::load_block(const ParticleChunk& c, std::size_t i, ViewBlock& out) const {
  const std::size_t n = std::min(kViewBlock, c.end - i);
  out.n = n;
  std::copy_n(&p_.x[i], n, out.x);
  std::copy_n(&p_.y[i], n, out.y);
  std::copy_n(&p_.z[i], n, out.z);
  std::copy_n(&p_.h[i], n, out.h);
  std::copy_n(&p_.q[i], n, out.q);
  std::fill_n(out.in, n, true);  // make_view_particles kept those in view only
}

std::vector<ParticleChunk> WorldParticles::chunks(std::size_t max_size) const {
  std::vector<ParticleChunk> out;
  std::size_t first = 0;
  for (std::size_t k = 0; k < parts_.size(); ++k) {
    split(k, parts_[k].size(), first, max_size, out);
    first += parts_[k].size();
  }
  return out;
}

std::vector<ParticleChunk> ViewParticleArrays::chunks(std::size_t max_size) const {
  std::vector<ParticleChunk> out;
  split(0, p_.size(), 0, max_size, out);
  return out;
}

DepthRange fit_depth_range(WorldParticles& w, double near_floor_ratio, double kappa,
                           double min_h_cells, bool uniform_slices) {
  return detail::fit_depth_range_of(w, near_floor_ratio, kappa, min_h_cells, uniform_slices,
                                    &w.in_view);
}

}  // namespace sphstream::runtime
