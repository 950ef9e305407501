// One ray segment of the CPU renderers' volume modes, as compositing.h defines it, shared by the
// reference's full and adaptive grids (reference_raycast.cpp, reference_adaptive.cpp) and the cpu
// backend (cpu_volume.cpp): the segment's
// volume part at the mean value (dvr, mixed) split at the iso crossings in order of f (ties in
// the order of the iso values), each surface Blinn–Phong shaded, opacities faded by the coverage
// when it is resampled. The normal is asked for only at crossings.
#pragma once

#include <glm/glm.hpp>

#include <algorithm>
#include <vector>

#include "runtime/core/compositing.h"
#include "runtime/core/render_settings.h"
#include "runtime/core/transfer_function.h"

namespace sphstream::runtime {

struct SegmentEnds {
  double sa, sb;  // field values at the segment's ends
  double ca, cb;  // coverages there (1 without coverage)
  double length;  // along the ray
};

struct IsoCrossing {
  double f, value;
};

// normal_at(f): view-space gradient at fraction f; on_hit(f, value) after each surface.
template <class NormalAt, class OnHit>
void composite_ray_segment(RayState& ray, const RenderSettings& s, const Classifier& tf,
                           bool coverage, const SegmentEnds& e, const glm::dvec3& dir,
                           std::vector<IsoCrossing>& crossings, NormalAt&& normal_at,
                           OnHit&& on_hit) {
  const bool volume = s.mode == RenderMode::Dvr || s.mode == RenderMode::Mixed;
  const bool surfaces = s.mode == RenderMode::Iso || s.mode == RenderMode::Mixed;
  double er = 0.0, eg = 0.0, eb = 0.0, sigma = 0.0;
  if (volume) {
    const Rgba cl = tf.at(0.5 * (e.sa + e.sb));
    const double alpha = coverage ? segment_opacity(cl[3], e.ca, e.cb) : cl[3];
    er = s.emission * alpha * cl[0];
    eg = s.emission * alpha * cl[1];
    eb = s.emission * alpha * cl[2];
    sigma = s.absorption * alpha;
  }
  crossings.clear();
  if (surfaces)
    for (double v : s.iso_values) {
      const double a = e.sa - v, b = e.sb - v;
      if ((a < 0.0 && b >= 0.0) || (a > 0.0 && b <= 0.0)) crossings.push_back({-a / (b - a), v});
    }
  if (crossings.empty()) {
    if (volume) composite_segment(ray, er, eg, eb, sigma, e.length);
    return;
  }
  std::stable_sort(crossings.begin(), crossings.end(),
                   [](const IsoCrossing& x, const IsoCrossing& y) { return x.f < y.f; });
  double f_prev = 0.0;
  for (const IsoCrossing& x : crossings) {
    if (volume) composite_segment(ray, er, eg, eb, sigma, (x.f - f_prev) * e.length);
    f_prev = x.f;
    const glm::dvec3 n = normal_at(x.f);
    const double n_len = glm::length(n);
    // A vanishing gradient (no defined normal) is shaded as if facing the light.
    const double n_dot_l = n_len > 0.0 ? glm::dot(n / n_len, -dir) : 1.0;
    const Rgba cl = tf.at(x.value);
    const auto shaded = blinn_phong({cl[0], cl[1], cl[2]}, n_dot_l);
    const double alpha =
        coverage ? crossing_opacity(s.iso_opacity, e.ca, e.cb, x.f) : s.iso_opacity;
    composite_surface(ray, shaded[0], shaded[1], shaded[2], alpha);
    on_hit(x.f, x.value);
  }
  if (volume) composite_segment(ray, er, eg, eb, sigma, (1.0 - f_prev) * e.length);
}

}  // namespace sphstream::runtime
