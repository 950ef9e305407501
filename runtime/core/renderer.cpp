#include "runtime/core/renderer.h"

#include <algorithm>
#include <cmath>

#include "runtime/core/opacity_length.h"
#include "runtime/core/transfer_function.h"

namespace sphstream::runtime {

nlohmann::json RenderStats::to_json() const {
  nlohmann::json j;
  j["backend"] = backend;
  j["device"] = device;
  if (!backend_reason.empty()) j["backend_reason"] = backend_reason;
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

namespace {

// RenderSettings::coverage for settings with a resolved transfer function and range.
bool needs_coverage(const RenderSettings& r, const FrameFigures& p) {
  if (r.mode == RenderMode::Column || !p.volumes || p.in_view == 0) return false;
  if (r.field.normalize) return true;
  const bool volume = r.mode == RenderMode::Dvr || r.mode == RenderMode::Mixed;
  if (volume && opacity_at_zero(r) > 0.0) return true;
  if (r.mode == RenderMode::Dvr) return false;
  // A non-negative field falls to its floor 0 at the edge of the data: its surfaces of positive
  // values there are the field's own. An iso value <= 0 there, or any on a signed field, would
  // also be drawn where the field only falls to the 0 of empty space.
  const bool is_signed = p.value_min < 0.0;
  return is_signed ||
         std::any_of(r.iso_values.begin(), r.iso_values.end(), [](double v) { return v <= 0.0; });
}

// fit_frame_depth of either kind of particles.
template <class Particles>
DepthRange fit_depth_as_rendered(Particles& p, const ViewTransform& view, const RenderSettings& s) {
  const double kappa = view.pixel_angle();
  return fit_depth_range(p, 1e-6, kappa, s.min_h_cells, s.mode != RenderMode::Column);
}

}  // namespace

DepthRange fit_frame_depth(const ViewParticles& p, const ViewTransform& view,
                           const RenderSettings& s) {
  return fit_depth_as_rendered(p, view, s);
}

DepthRange fit_frame_depth(WorldParticles& w, const ViewTransform& view, const RenderSettings& s) {
  return fit_depth_as_rendered(w, view, s);
}

RenderSettings resolve_settings(const RenderSettings& s, const ViewParticles& p,
                                const DepthRange& depth) {
  const FrameFigures f{p.size(), p.size() > 0 && p.w.size() == p.size(), p.value_min, p.value_max,
                       [&](const RenderSettings& r) { return max_opacity_length(p, r); }};
  return resolve_settings(s, f, depth);
}

RenderSettings resolve_settings(const RenderSettings& s, const FrameFigures& p,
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
  const bool fit_lo = std::isnan(r.range_min), fit_hi = std::isnan(r.range_max);
  // The column mode classifies no particle value: its image's colours span a range of column
  // density (image.h's column_colour_range), the user's or the image's own, not the particles'.
  if (r.mode != RenderMode::Column) {
    // The particles' values and the originals' their representatives stand for.
    const auto widened = [](double v, double lod, bool is_max) {
      if (std::isnan(lod)) return v;
      if (std::isnan(v)) return lod;
      return is_max ? std::max(v, lod) : std::min(v, lod);
    };
    const double value_max = widened(p.value_max, r.lod_value_max, true);
    const double value_min = widened(p.value_min, r.lod_value_min, false);
    if (std::isnan(r.range_max)) r.range_max = std::isnan(value_max) ? 1.0 : value_max;
    if (std::isnan(r.range_min)) {
      r.range_min = std::isnan(value_min) ? 0.0 : value_min;
      // Log scale: at most four decades below the maximum. A fitted minimum reaching further
      // (the diffuse outskirts of a halo or a Plummer sphere span ten decades) would make all
      // but the emptiest space opaque under the linear opacity ramp.
      if (r.log_scale) r.range_min = std::max(r.range_min, r.range_max * 1e-4);
    }
    if (r.log_scale && !(r.range_min > 0.0)) r.range_min = r.range_max * 1e-6;
    if (!(r.range_max > r.range_min))
      r.range_max = r.range_min + (r.range_min != 0 ? std::fabs(r.range_min) : 1.0);
  }
  if (r.tf == "auto") {
    // A signed field: centre a diverging map on 0, both signs equally far from it.
    const bool straddles = !r.log_scale && r.range_min < 0.0 && 0.0 < r.range_max;
    r.tf = straddles ? kDivergingTf : "viridis";
    if (straddles) {
      const double a = std::max(-r.range_min, r.range_max);
      if (fit_lo) r.range_min = -a;
      if (fit_hi) r.range_max = a;
    }
  }
  r.coverage = needs_coverage(r, p);
  const bool volume = r.mode == RenderMode::Dvr || r.mode == RenderMode::Mixed;
  if (std::isnan(r.absorption)) {
    const double lambda = volume && p.opacity_length ? p.opacity_length(r) : std::nan("");
    if (lambda > 0.0 && std::isfinite(lambda))
      r.absorption = kDefaultOpticalDepth / lambda;
    else
      r.absorption = depth.empty ? 1.0 : 4.0 / (depth.z_far - depth.z_near);
  }
  if (std::isnan(r.emission)) r.emission = r.absorption;
  return r;
}

}  // namespace sphstream::runtime
