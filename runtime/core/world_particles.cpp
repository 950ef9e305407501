// WorldParticles and ViewParticleArrays (world_particles.h).
#include "runtime/core/world_particles.h"

#include <algorithm>
#include <stdexcept>

#include "runtime/core/depth_fit.h"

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
  for (const formats::ParticleColumns& c : parts) {
    Part& p = parts_.emplace_back(Part{c, std::nullopt});
    const Dense d{c.x.doubles(), c.y.doubles(), c.z.doubles(), c.h.doubles(), c.mass.doubles()};
    if (d.x && d.y && d.z && d.h && d.mass) p.dense = d;
    size_ += c.size();
  }
}

std::vector<ParticleChunk> WorldParticles::chunks(std::size_t max_size) const {
  std::vector<ParticleChunk> out;
  std::size_t first = 0;
  for (std::size_t k = 0; k < parts_.size(); ++k) {
    split(k, parts_[k].columns.size(), first, max_size, out);
    first += parts_[k].columns.size();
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
