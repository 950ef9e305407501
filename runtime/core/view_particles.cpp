#include "runtime/core/view_particles.h"

#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cmath>
#include <limits>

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
                                  const FieldSpec& field, const std::string& source) {
  const std::size_t n = batch.size();
  const bool is_density = field.name == "density" || field.name == "Density";
  const std::vector<double>* values = nullptr;
  if (!is_density) {
    values = batch.column(field.name);
    if (!values) throw formats::InputError(source, field.name, -1, "no such field in the input");
  }
  const bool need_rho = field.normalize || !is_density;
  if (need_rho && !batch.has_density())
    throw formats::InputError(source, "Density", -1,
                              "missing; needed for the volume weights m/rho");

  const double ty = view.tan_half_fov_y(), tx = ty * view.aspect();
  std::vector<char> keep(n, 0);
  std::vector<glm::dvec3> pv(n);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n), [&](const auto& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      pv[i] = view.to_view({batch.x[i], batch.y[i], batch.z[i]});
      keep[i] = sphere_in_frustum(pv[i], 2.0 * batch.h[i], tx, ty);
    }
  });

  ViewParticles out;
  const std::size_t kept = std::count(keep.begin(), keep.end(), 1);
  out.reserve(kept);
  if (field.normalize) out.w.reserve(kept);
  out.value_min = std::numeric_limits<double>::infinity();
  out.value_max = -out.value_min;
  const std::vector<double>* range_values = is_density ? &batch.density : values;
  for (std::size_t i = 0; i < n; ++i) {
    if (!keep[i]) continue;
    if (!range_values->empty()) {
      out.value_min = std::min(out.value_min, (*range_values)[i]);
      out.value_max = std::max(out.value_max, (*range_values)[i]);
    }
    out.x.push_back(pv[i].x);
    out.y.push_back(pv[i].y);
    out.z.push_back(pv[i].z);
    out.h.push_back(batch.h[i]);
    const double vol = need_rho ? batch.mass[i] / batch.density[i] : 0.0;
    out.q.push_back(is_density ? batch.mass[i] : vol * (*values)[i]);
    if (field.normalize) out.w.push_back(vol);
  }
  if (!(out.value_min <= out.value_max))
    out.value_min = out.value_max = std::numeric_limits<double>::quiet_NaN();
  return out;
}

DepthRange fit_depth_range(const ViewParticles& p, double near_floor_ratio) {
  DepthRange range;
  if (p.size() == 0) return range;
  using Pair = std::pair<double, double>;
  const Pair inf{std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
  const Pair mm = tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, p.size()), inf,
      [&](const auto& r, Pair acc) {
        for (std::size_t i = r.begin(); i != r.end(); ++i) {
          acc.first = std::min(acc.first, p.z[i] - 2.0 * p.h[i]);
          acc.second = std::max(acc.second, p.z[i] + 2.0 * p.h[i]);
        }
        return acc;
      },
      [](Pair a, Pair b) { return Pair{std::min(a.first, b.first), std::max(a.second, b.second)}; });
  range.z_far = mm.second;
  range.z_near = std::max(mm.first, mm.second * near_floor_ratio);
  range.empty = !(range.z_far > 0.0);
  return range;
}

}  // namespace sphstream::runtime
