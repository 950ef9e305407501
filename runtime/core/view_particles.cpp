#include "runtime/core/view_particles.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include "formats/input_error.h"
#include "runtime/core/depth_fit.h"
#include "runtime/core/world_particles.h"

namespace sphstream::runtime {

void ViewParticles::reserve(std::size_t n) {
  for (auto* v : {&x, &y, &z, &h, &q}) v->reserve(n);
}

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

  const FrustumTest frustum(view);
  auto kept_at = [&](const Block& blk, std::size_t i, glm::dvec3& pv) {
    const formats::ParticleBatch& b = *blk.part;
    pv = view.to_view(glm::dvec3(b.x[i], b.y[i], b.z[i]) + blk.shift);
    return frustum.meets(pv, 2.0 * b.h[i]) && !(clip.enabled && clip.outside(pv, 2.0 * b.h[i]));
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
                           double min_h_cells, bool uniform_slices) {
  return detail::fit_depth_range_of(ViewParticleArrays(p), near_floor_ratio, kappa, min_h_cells,
                                    uniform_slices);
}

std::vector<double> widened_smoothing(const ViewParticles& p, double kappa, double min_h_cells) {
  std::vector<double> h(p.size());
  for (std::size_t n = 0; n < p.size(); ++n) h[n] = widened_h(p.h[n], p.z[n], kappa, min_h_cells);
  return h;
}

DepthRange with_user_depth(DepthRange depth, double z_near, double z_far, std::size_t in_view) {
  if (z_near > 0.0) depth.z_near = z_near, depth.z_uniform = 0.0;
  if (z_far > 0.0) depth.z_far = z_far;
  if ((z_near > 0.0 || z_far > 0.0) && !(depth.z_far > depth.z_near))
    throw std::invalid_argument("--near must be smaller than --far");
  if (z_near > 0.0 && z_far > 0.0) depth.empty = in_view == 0;
  return depth;
}

double uniform_slices_end(double z_far, double kappa,
                          const std::function<double(double)>& h_min_before) {
  const double log_ratio = std::log((2.0 + kappa) / (2.0 - kappa));
  double z_c = z_far;
  for (int it = 0; it < 16; ++it) {
    const double next = std::min(z_c, 0.25 * h_min_before(z_c) / log_ratio);
    if (!(next < z_c * (1.0 - 1e-9))) break;
    z_c = next;
  }
  return z_c;
}

}  // namespace sphstream::runtime
