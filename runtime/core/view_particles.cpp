#include "runtime/core/view_particles.h"

#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include "formats/input_error.h"

namespace sphstream::runtime {

void ViewParticles::reserve(std::size_t n) {
  for (auto* v : {&x, &y, &z, &h, &q}) v->reserve(n);
}

namespace {

// Signed distances of a view-space point from the four side planes of the frustum (positive
// outside); the support sphere meets the frustum iff all four and the z = 0 plane test pass.
bool sphere_in_frustum(const glm::dvec3& p, double radius, double tx, double ty) {
  if (p.z + radius <= 0.0) return false;
  const double nx = 1.0 / std::sqrt(1.0 + tx * tx), ny = 1.0 / std::sqrt(1.0 + ty * ty);
  if ((p.x - tx * p.z) * nx > radius) return false;
  if ((-p.x - tx * p.z) * nx > radius) return false;
  if ((p.y - ty * p.z) * ny > radius) return false;
  if ((-p.y - ty * p.z) * ny > radius) return false;
  return true;
}

}  // namespace

ViewParticles make_view_particles(const formats::ParticleBatch& batch, const ViewTransform& view,
                                  const FieldSpec& field, const std::string& source,
                                  const ClipBox& clip) {
  const formats::ParticleBatch* one = &batch;
  return make_view_particles(std::span<const formats::ParticleBatch* const>(&one, 1), view, field,
                             source, clip);
}

ViewParticles make_view_particles(std::span<const formats::ParticleBatch* const> parts,
                                  const ViewTransform& view, const FieldSpec& field,
                                  const std::string& source, const ClipBox& clip,
                                  std::span<const glm::dvec3> shifts) {
  if (!shifts.empty() && shifts.size() != parts.size())
    throw std::invalid_argument("make_view_particles: one shift per part");
  const bool is_density = field.is_density();
  const bool need_rho = field.normalize || !is_density;
  // Blocks of at most kBlock particles of one part: the unit of both passes.
  constexpr std::size_t kBlock = 1 << 16;
  struct Block {
    const formats::ParticleBatch* part;
    glm::dvec3 shift;
    std::size_t begin, end;
    std::size_t kept = 0, offset = 0;
    double value_min = 0.0, value_max = 0.0;
  };
  std::vector<Block> blocks;
  bool has_rho = true;  // every part has the density
  for (std::size_t n = 0; n < parts.size(); ++n) {
    const formats::ParticleBatch& b = *parts[n];
    const glm::dvec3 shift = shifts.empty() ? glm::dvec3(0.0) : shifts[n];
    if (b.size() == 0) continue;
    if (!is_density && !b.column(field.name))
      throw formats::InputError(source, field.name, -1, "no such field in the input");
    if (need_rho && !b.has_density())
      throw formats::InputError(source, "Density", -1,
                                "missing; needed for the volume weights m/rho");
    has_rho = has_rho && b.has_density();
    for (std::size_t i = 0; i < b.size(); i += kBlock)
      blocks.push_back({&b, shift, i, std::min(b.size(), i + kBlock)});
  }

  const double ty = view.tan_half_fov_y(), tx = ty * view.aspect();
  auto kept_at = [&](const Block& blk, std::size_t i, glm::dvec3& pv) {
    const formats::ParticleBatch& b = *blk.part;
    pv = view.to_view(glm::dvec3(b.x[i], b.y[i], b.z[i]) + blk.shift);
    return sphere_in_frustum(pv, 2.0 * b.h[i], tx, ty) &&
           !(clip.enabled && clip.outside(pv, 2.0 * b.h[i]));
  };
  tbb::parallel_for(std::size_t{0}, blocks.size(), [&](std::size_t k) {
    Block& blk = blocks[k];
    glm::dvec3 pv;
    for (std::size_t i = blk.begin; i < blk.end; ++i) blk.kept += kept_at(blk, i, pv);
  });
  std::size_t total = 0;
  for (Block& blk : blocks) blk.offset = std::exchange(total, total + blk.kept);

  ViewParticles out;
  out.clip = clip;
  for (auto* v : {&out.x, &out.y, &out.z, &out.h, &out.q}) v->resize(total);
  // w whenever it is wanted and the density exists (FieldSpec::weights): all parts or none.
  const bool with_w = field.normalize || (field.weights && has_rho);
  if (with_w) out.w.resize(total);
  tbb::parallel_for(std::size_t{0}, blocks.size(), [&](std::size_t k) {
    Block& blk = blocks[k];
    const formats::ParticleBatch& b = *blk.part;
    const std::vector<double>* values = is_density ? nullptr : b.column(field.name);
    const std::vector<double>& range_values = is_density ? b.density : *values;
    blk.value_min = std::numeric_limits<double>::infinity();
    blk.value_max = -blk.value_min;
    std::size_t o = blk.offset;
    glm::dvec3 pv;
    for (std::size_t i = blk.begin; i < blk.end; ++i) {
      if (!kept_at(blk, i, pv)) continue;
      if (!range_values.empty()) {
        blk.value_min = std::min(blk.value_min, range_values[i]);
        blk.value_max = std::max(blk.value_max, range_values[i]);
      }
      out.x[o] = pv.x;
      out.y[o] = pv.y;
      out.z[o] = pv.z;
      out.h[o] = b.h[i];
      const double vol = need_rho || with_w ? b.mass[i] / b.density[i] : 0.0;
      out.q[o] = is_density ? b.mass[i] : vol * (*values)[i];
      if (with_w) out.w[o] = vol;
      ++o;
    }
  });
  out.value_min = std::numeric_limits<double>::infinity();
  out.value_max = -out.value_min;
  for (const Block& blk : blocks) {
    if (blk.kept == 0) continue;
    out.value_min = std::min(out.value_min, blk.value_min);
    out.value_max = std::max(out.value_max, blk.value_max);
  }
  if (!(out.value_min <= out.value_max))
    out.value_min = out.value_max = std::numeric_limits<double>::quiet_NaN();
  return out;
}

DepthRange fit_depth_range(const ViewParticles& p, double near_floor_ratio, double kappa,
                           double min_h_cells) {
  DepthRange range;
  if (p.size() == 0) return range;
  // The nearest support front, the farthest back, and the near plane: each particle's own front,
  // floored at near_floor_ratio of its own back. (Floored at the ratio of the overall far, one
  // smoothing length of 1e8 among particles of 0.1 put the near plane at 200 and clipped all the
  // others away.)
  struct Extent {
    double front, back, near;
  };
  const double inf = std::numeric_limits<double>::infinity();
  const Extent mm = tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, p.size()), Extent{inf, -inf, inf},
      [&](const auto& r, Extent acc) {
        for (std::size_t i = r.begin(); i != r.end(); ++i) {
          const double h = widened_h(p.h[i], p.z[i], kappa, min_h_cells);
          const double front = p.z[i] - 2.0 * h, back = p.z[i] + 2.0 * h;
          acc.front = std::min(acc.front, front);
          acc.back = std::max(acc.back, back);
          acc.near = std::min(acc.near, std::max(front, back * near_floor_ratio));
        }
        return acc;
      },
      [](Extent a, Extent b) {
        return Extent{std::min(a.front, b.front), std::max(a.back, b.back),
                      std::min(a.near, b.near)};
      });
  range.z_far = mm.back;
  range.z_near = mm.near;
  range.empty = !(range.z_far > 0.0);
  if (kappa > 0.0 && !range.empty && mm.front <= 0.0) {
    // Smallest h of the supports reaching in front of z_c, for a shrinking z_c.
    auto h_min_before = [&](double z_c) {
      return tbb::parallel_reduce(
          tbb::blocked_range<std::size_t>(0, p.size()), std::numeric_limits<double>::infinity(),
          [&](const auto& r, double acc) {
            for (std::size_t i = r.begin(); i != r.end(); ++i)
              if (p.z[i] - 2.0 * p.h[i] < z_c) acc = std::min(acc, p.h[i]);
            return acc;
          },
          [](double a, double b) { return std::min(a, b); });
    };
    const double log_ratio = std::log((2.0 + kappa) / (2.0 - kappa));
    double z_c = range.z_far;
    for (int it = 0; it < 16; ++it) {
      const double next = std::min(z_c, 0.25 * h_min_before(z_c) / log_ratio);
      if (!(next < z_c * (1.0 - 1e-9))) break;
      z_c = next;
    }
    if (z_c > range.z_near) range.z_uniform = z_c;
  }
  return range;
}

std::vector<double> widened_smoothing(const ViewParticles& p, double kappa, double min_h_cells) {
  std::vector<double> h(p.size());
  for (std::size_t n = 0; n < p.size(); ++n) h[n] = widened_h(p.h[n], p.z[n], kappa, min_h_cells);
  return h;
}

}  // namespace sphstream::runtime
