#include "runtime/core/renderer.h"

#include <algorithm>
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
  if (r.mode == RenderMode::Iso && !r.iso_values.empty() && std::isnan(r.range_min) &&
      std::isnan(r.range_max)) {
    const auto [lo, hi] = std::minmax_element(r.iso_values.begin(), r.iso_values.end());
    // One value: put it a third of the way up the map (its colour is then neither end's).
    r.range_min = *lo < *hi ? *lo : *lo - 0.5 * std::fabs(*lo);
    r.range_max = *lo < *hi ? *hi : *hi + std::fabs(*hi);
    if (r.log_scale && *lo == *hi) {
      r.range_min = *lo / 2.0;
      r.range_max = *hi * 2.0;
    }
  }
  if (std::isnan(r.range_max)) r.range_max = std::isnan(p.value_max) ? 1.0 : p.value_max;
  if (std::isnan(r.range_min)) {
    r.range_min = std::isnan(p.value_min) ? 0.0 : p.value_min;
    // Log scale: at most four decades below the maximum. A fitted minimum reaching further
    // (the diffuse outskirts of a halo or a Plummer sphere span ten decades) would make all
    // but the emptiest space opaque under the linear opacity ramp.
    if (r.log_scale) r.range_min = std::max(r.range_min, r.range_max * 1e-4);
  }
  if (r.log_scale && !(r.range_min > 0.0)) r.range_min = r.range_max * 1e-6;
  if (!(r.range_max > r.range_min))
    r.range_max = r.range_min + (r.range_min != 0 ? std::fabs(r.range_min) : 1.0);
  if (std::isnan(r.absorption))
    r.absorption = depth.empty ? 1.0 : 4.0 / (depth.z_far - depth.z_near);
  if (std::isnan(r.emission)) r.emission = r.absorption;
  return r;
}

}  // namespace sphstream::runtime
