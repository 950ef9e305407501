#include "runtime/core/renderer.h"

#include <cmath>

namespace sphstream::runtime {

nlohmann::json RenderStats::to_json() const {
  nlohmann::json j;
  j["backend"] = backend;
  j["device"] = device;
  j["stage_seconds"] = stage_seconds;
  j["particles_in_view"] = particles_in_view;
  j["particles_resampled"] = particles_resampled;
  j["particle_pixel_pairs"] = particle_pixel_pairs;
  j["grid"] = {{"columns", grid_columns}, {"rows", grid_rows}, {"slices", grid_slices}};
  j["slabs"] = {{"total", slabs_total}, {"processed", slabs_processed}, {"skipped", slabs_skipped}};
  j["gpu_bytes"] = gpu_bytes;
  if (!extra.is_null()) j["extra"] = extra;
  return j;
}

RenderSettings resolve_settings(const RenderSettings& s, const ViewParticles& p,
                                const DepthRange& depth) {
  RenderSettings r = s;
  if (std::isnan(r.range_max)) r.range_max = std::isnan(p.value_max) ? 1.0 : p.value_max;
  if (std::isnan(r.range_min)) r.range_min = std::isnan(p.value_min) ? 0.0 : p.value_min;
  if (r.log_scale && !(r.range_min > 0.0)) r.range_min = r.range_max * 1e-6;
  if (!(r.range_max > r.range_min)) r.range_max = r.range_min + (r.range_min != 0 ? std::fabs(r.range_min) : 1.0);
  if (std::isnan(r.absorption))
    r.absorption = depth.empty ? 1.0 : 4.0 / (depth.z_far - depth.z_near);
  return r;
}

}  // namespace sphstream::runtime
