// ReferenceRenderer: the double-precision CPU renderer that both the tests and the GL renderer are
// held against. It evaluates the formulas of runtime/core exactly, with no approximation beyond
// the shared discretisation (the perspective grid, the baked transfer function):
//   column  — Σ q_j F_j over the ray segment z ∈ [near, far] through each pixel centre, F the
//             kernel's exact line integral (line_integral.h), partial for particles straddling
//             near or far; h widened with κ = 2 tan(θ/2)/height.
//   dvr, iso, mixed — the field at every vertex of the perspective grid's columns, evaluated
//             exactly (raw or Shepard-normalised), composited front to back (compositing.h).
// Work is binned by screen tiles (screen_bins.h) so its cost is O(particle–ray pairs) and is
// spread over TBB threads. Independent of any GL code.
#pragma once

#include <glm/glm.hpp>

#include <vector>

#include "runtime/core/grid_samples.h"
#include "runtime/core/perspective_grid.h"
#include "runtime/core/renderer.h"

namespace sphstream::runtime {

class ReferenceRenderer : public Renderer {
 public:
  RenderResult render(const Frame& frame) override;
};

// Brute force, O(N): the raw numerator Σ q_j W(|x − x_j|, h_eff,j) at a view-space point, with
// h_eff = widened_h(h_j, z_j, kappa, settings.min_h_cells); the Shepard denominator
// Σ w_j W(...) into *denominator when given (0 if the particles carry no w).
double reference_field(const ViewParticles& p, const RenderSettings& settings, double kappa,
                       glm::dvec3 view_point, double* denominator = nullptr);

// Numerator and (when frame.settings.field.normalize) denominator at all vertices of slices
// [k0, k1) of `grid` (grid_samples.h), h widened with the grid's κ. Exact; tile-binned.
GridSamples reference_resample(const Frame& frame, const PerspectiveGrid& grid, int k0, int k1);

// One ray of the dvr / iso / mixed modes, for tests and debugging: the field samples at the
// column's vertices (all slices), the composited result, the depth (view z) and iso value of
// each surface crossing composited, in order, and the last slice used (early termination).
struct ReferenceRay {
  std::vector<double> samples;
  double r = 0.0, g = 0.0, b = 0.0, transmittance = 1.0;
  std::vector<double> hit_depths, hit_values;
  int last_slice = 0;
};
ReferenceRay reference_trace_ray(const Frame& frame, int i, int j);

// The data-adaptive grid's field (brick_grid.h, brick_march.h; settings.grid_cell_factor) at
// continuous grid indices (i, j, k), each point taken in the first slab whose closed slice range
// holds it — for tests of continuity and of the adaptive grid's error.
std::vector<double> reference_adaptive_field(const Frame& frame,
                                             const std::vector<glm::dvec3>& ijk);

}  // namespace sphstream::runtime
