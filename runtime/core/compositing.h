// Front-to-back compositing along one ray, the formulas both renderers use
// (shaders/common/compositing.glsl mirrors them, carrying the opacity 1 − T in float where these
// carry T in double: the same sums, and a faint ray's opacity keeps its digits in float).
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
// boundary the one-sided difference is used. Shading is Blinn–Phong with a headlight (the light
// at the eye, so l̂ = ĥ = −ray direction and n̂·ĥ = n̂·l̂):
//     shaded = colour · (ka + kd·|n̂·l̂|) + ks·|n̂·l̂|^shininess,  colour = rgb(t(v)),
// the specular part white; composite_surface premultiplies it by the surface's opacity.
//
// Coverage (when RenderSettings::coverage): C(x) = Σ (m_j/ρ_j) W_j(x), the Shepard denominator,
// is resampled beside the field. It is 0 in empty space and ≈ 1 inside a well-sampled fluid
// (partition of unity), so it tells "no data" from "a field value of 0". A segment's opacity is
// α(t(s̄))·coverage_fade(C̄), C̄ = (C_k + C_{k+1})/2 like s̄; a surface's opacity is
// iso_opacity·coverage_fade(C(f)), C(f) = (1 − f)·C_k + f·C_{k+1} the coverage at the crossing.
#pragma once

#include <algorithm>
#include <array>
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
  // (1 − e^{−τ})/σ, with its series near τ = 0 so no 0/0; beyond τ = 1e-4 the cancellation in
  // 1 − e^{−τ} costs at most 1e-16/τ <= 1e-12 relative. One exp per segment (expm1 and exp were
  // a tenth of a CPU ray march).
  const double e = std::exp(-tau);
  const double weight = tau > 1e-4 ? (1.0 - e) / sigma : length * (1.0 - 0.5 * tau);
  ray.r += ray.transmittance * er * weight;
  ray.g += ray.transmittance * eg * weight;
  ray.b += ray.transmittance * eb * weight;
  ray.transmittance *= e;
}

inline void composite_surface(RayState& ray, double r, double g, double b, double alpha) {
  ray.r += ray.transmittance * alpha * r;
  ray.g += ray.transmittance * alpha * g;
  ray.b += ray.transmittance * alpha * b;
  ray.transmittance *= 1.0 - alpha;
}

// Blinn–Phong terms, mirrored in compositing.glsl. ka + kd + ks = 1: a white surface facing the
// light is exactly white, so no shaded colour exceeds 1 (nothing clips in an 8-bit image), while
// the ambient 0.15 keeps grazing parts of a surface visible. Shininess 32: a highlight a few
// degrees wide (|n̂·l̂|^32 halves at 12°), which shows the curvature of a blob without hiding its
// colour.
inline constexpr double kAmbient = 0.15, kDiffuse = 0.6, kSpecular = 0.25, kShininess = 32.0;

// The shaded colour of a surface of colour `base` whose normal makes n_dot_l with the light.
inline std::array<double, 3> blinn_phong(const std::array<double, 3>& base, double n_dot_l) {
  const double nl = std::fabs(n_dot_l);
  const double diffuse = kAmbient + kDiffuse * nl;
  const double specular = nl > 0.0 ? kSpecular * std::pow(nl, kShininess) : 0.0;
  return {base[0] * diffuse + specular, base[1] * diffuse + specular, base[2] * diffuse + specular};
}

// Coverage C below which the transfer function's opacity is faded: inside a uniform fluid C ≈ 1
// and at its free surface C ≈ 1/2 (half of each kernel lies outside), so the fluid keeps its full
// opacity up to its surface and only the thin skin of kernel tails beyond it (C from 1/2 to 0)
// fades out, where the raw field is an artefact of the kernel's edge rather than of the data.
inline constexpr double kCoverageFull = 0.5;

// 0 at C = 0 (empty space), 1 from C = kCoverageFull on, smoothstep (C¹) between: no visible
// edge where a region fades out, and flat at C = 0 so float noise in nearly empty space stays
// nearly transparent.
inline double coverage_fade(double coverage) {
  const double x = std::clamp(coverage / kCoverageFull, 0.0, 1.0);
  return x * x * (3.0 - 2.0 * x);
}

// A segment's opacity α of the transfer function, faded by its mean coverage.
inline double segment_opacity(double alpha, double c0, double c1) {
  return alpha * coverage_fade(0.5 * (c0 + c1));
}

// An iso-surface's opacity at the crossing fraction f of a segment, faded by the coverage there:
// a crossing into empty space (e.g. iso value 0, or a value between 0 and a signed field,
// crossed where the field falls to the 0 of empty space) sits where C → 0 and is not drawn,
// continuously in f (no surface pops in or out as the camera moves).
inline double crossing_opacity(double opacity, double c0, double c1, double f) {
  return opacity * coverage_fade((1.0 - f) * c0 + f * c1);
}

}  // namespace sphstream::runtime
