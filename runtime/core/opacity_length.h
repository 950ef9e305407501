// The default absorption of dvr and mixed from the data (RenderSettings::absorption NaN).
//
// A ray's optical depth is absorption · Λ with Λ = ∫ α(t(f)) ds its opacity length. Λ is estimated
// from the particles without resampling anything: inside the fluid the field is ≈ A_j across the
// volume V_j = m_j/ρ_j = w_j a particle stands for, so a particle adds α_j V_j, spread over the
// cross-section of the ray bundle at its depth, to the rays through it. Over coarse angular bins
// (u = x/z, v = y/z, each Δu × Δv, of cross-section Δu Δv z² at depth z, where a ray's length per
// depth is |d| = √(1 + u² + v²)):
//     Λ_bin ≈ Σ_j α_j V_j · min(|d_j| / (Δu Δv z_j²), f(0)/h_j²)
// the cap f(0)/h² (the kernel's column through its centre per unit volume, line_integral.h) for a
// particle wider than its bin, which cannot put more on one ray than its own peak column. Bins:
// about 256 particles each, at most 64 × 64, over the angular extent of the particles wholly in
// front of the eye; each particle shared bilinearly between the four nearest bin centres; the
// densest of the bins inside the outermost ring.
// The absorption then takes the densest bin to kDefaultOpticalDepth.
#pragma once

#include "runtime/core/render_settings.h"
#include "runtime/core/view_particles.h"

namespace sphstream::runtime {

// τ = 4 on the densest ray: e⁻⁴ ≈ 2% of what lies behind it shows through, so it shows its own
// colour (98% opaque), while a ray with a quarter of its opacity length keeps 63% transmittance
// and one with a tenth 33% — the range of the view is spread over the image's brightness instead
// of most of it black (too thin) or saturated (too thick). 4 is also what the old depth-range
// rule aimed for through an opaque range.
inline constexpr double kDefaultOpticalDepth = 4.0;

// Λ of the densest bin, for settings whose transfer function and range are resolved; NaN when
// the particles carry no volumes (w) or none lies in front of the eye, 0 when nothing in view
// is opaque.
double max_opacity_length(const ViewParticles& p, const RenderSettings& s);

}  // namespace sphstream::runtime
