// Front-to-back compositing along one ray, the formulas both renderers use
// (shaders/common/compositing.glsl mirrors them).
//
// Samples s_k are the field at the perspective-grid vertices of the ray's column. The segment
// between samples k and k+1 has length L_k = |d|·(z_{k+1} − z_k) (PerspectiveGrid::
// segment_length) and the value s̄ = (s_k + s_{k+1})/2, classified through the transfer function
// as (rgb, α)(t(s̄)) with emission ε = emission·α·rgb and extinction σ = absorption·α: both scale
// with the opacity α, so a transparent region (α = 0, e.g. empty space) emits nothing, while the
// two scales stay independent (absorption 0 gives emission-only projection). Emission-absorption
// with the segment
// constant is integrated exactly, which is what corrects opacity for the growing step:
//     C += T · ε(s̄) · (1 − e^{−σ(s̄)L}) / σ(s̄)     (→ T·ε·L as σ → 0)
//     T *= e^{−σ(s̄)L}
// With σ = 0 and ε(s) = s (a white transfer function with α = t over [0, max]) this is the
// trapezoidal rule for ∫ s dl: DVR then reproduces the column density.
//
// Iso-surface v is crossed inside a segment when (s_k − v) and (s_{k+1} − v) differ in sign
// (s_{k+1} == v counts); the crossing is at fraction f = (v − s_k)/(s_{k+1} − s_k). In mixed mode
// the segment is split there: volume [0, f], then the surface (C += T·α·shade, T *= 1 − α), then
// volume [f, 1], several crossings in order of f. The surface normal is the gradient of the field,
// interpolated linearly in f between the vertex gradients, each taken by central differences in
// grid index space and mapped to view space through J^{-T} (PerspectiveGrid::jacobian); at a grid
// boundary the one-sided difference is used. Shading is a headlight:
//     shade = colour · (0.25 + 0.75·|n̂·l̂|),  l̂ = −ray direction,  colour = rgb(t(v)).
#pragma once

#include <cmath>

namespace sphstream::runtime {

struct RayState {
  double r = 0.0, g = 0.0, b = 0.0;  // accumulated (premultiplied) colour
  double transmittance = 1.0;
};

// Emission-absorption over a segment of length L with constant emission (er, eg, eb) and
// extinction sigma.
inline void composite_segment(RayState& ray, double er, double eg, double eb, double sigma,
                              double length) {
  const double tau = sigma * length;
  // (1 − e^{−τ})/σ, with its series near τ = 0 so no 0/0 and no cancellation.
  const double weight = tau > 1e-4 ? -std::expm1(-tau) / sigma : length * (1.0 - 0.5 * tau);
  ray.r += ray.transmittance * er * weight;
  ray.g += ray.transmittance * eg * weight;
  ray.b += ray.transmittance * eb * weight;
  ray.transmittance *= std::exp(-tau);
}

inline void composite_surface(RayState& ray, double r, double g, double b, double alpha) {
  ray.r += ray.transmittance * alpha * r;
  ray.g += ray.transmittance * alpha * g;
  ray.b += ray.transmittance * alpha * b;
  ray.transmittance *= 1.0 - alpha;
}

inline double headlight_shade(double n_dot_l) { return 0.25 + 0.75 * std::fabs(n_dot_l); }

}  // namespace sphstream::runtime
