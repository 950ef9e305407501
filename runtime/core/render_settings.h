// RenderSettings: everything both renderers (the CPU reference and GL) take besides the camera
// and the particles. Both sides read the same struct, so a CPU-vs-GL comparison is at the same
// discretisation by construction.
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "runtime/core/kernel.h"
#include "runtime/core/view_particles.h"

namespace sphstream::runtime {

enum class RenderMode { Column, Dvr, Iso, Mixed };
// Discretisation of the volume modes: the full perspective grid (every vertex), or the
// data-adaptive grid (brick_grid.h: each brick at the coarsest level resolving its particles,
// empty bricks skipped).
enum class GridKind { Full, Adaptive };
GridKind parse_grid(const std::string& name);    // full | adaptive
RenderMode parse_mode(const std::string& name);  // column | dvr | iso | mixed
const char* mode_name(RenderMode m);

// Measured on a 1e5 Plummer sphere, 256², camera inside (bench scene), iso 0.02,0.2: against
// the exact reference, 8 cells 6.2e-2 rel. L2 in 16.3 s, 16 cells 1.0e-2 in 19.9 s, 32 cells
// 1.3e-6 in 28.0 s (reference 31.5 s).
inline constexpr double kIsoResampleMaxRadius = 16.0;

// Adaptive grid: lattice cell <= c · h_min (brick_grid.h), depth lattice one level finer.
// Measured (bench/adaptive_grid.sh, rel. L2 against the exact image): on the dam-break column at
// 640x360, c = 0.75 (level 1) gives iso 1.6e-2, mixed 1.6e-2, dvr 8.5e-3, within the bounds the
// project set (2e-2, 1e-2); on the 1e5 Plummer sphere, dvr 3.2e-3. c = 0.35 (level 0 on the
// column) is 2-3x slower at 6e-4.
inline constexpr double kDefaultGridCellFactor = 0.75;

struct RenderSettings {
  RenderMode mode = RenderMode::Column;
  KernelType kernel = KernelType::CubicSplineM4;
  FieldSpec field;

  // Widening: h_eff = max(h, min_h_cells · κ · z) (view_particles.h), κ the grid's (or, for the
  // column mode, the image's) lateral cell size per unit depth. 0 disables it.
  double min_h_cells = 1.0;

  // Perspective grid: one column per pixel (columns × rows = image size); slices per slab.
  int slab_slices = 32;
  // Volume modes: full or adaptive grid; with the adaptive grid, a brick's lattice cells are at
  // most grid_cell_factor times the smallest smoothing length reaching it (brick_grid.h; the
  // README's table gives its error against time). The command line defaults to adaptive for the
  // GL backend; the library default stays the exact full grid.
  GridKind grid = GridKind::Full;
  double grid_cell_factor = kDefaultGridCellFactor;
  // Adaptive grid: a brick's depth lattice is 2^grid_depth_finer times finer than its columns
  // (at most every slice), for the rays' sampling along depth (brick_grid.h).
  int grid_depth_finer = 1;

  // Column mode, 2D level of detail (DESIGN.md "Leave out what a scene does not need"): a
  // particle whose footprint radius exceeds this many pixels is splatted into a coarser image
  // level (factor 2 per level) and upsampled; 0 disables it. The CPU reference is always exact.
  double splat_max_radius_px = 16.0;

  // dvr / iso / mixed, 3D level of detail: a particle whose support radius exceeds this many
  // lateral grid cells (at the far side of its support) is resampled into a coarser lattice of
  // the slab's vertices (every 2^L-th column, row and slice, L >= 1 chosen per particle) and
  // interpolated trilinearly into the slab; 0 disables it. The CPU reference is always exact.
  // 8 suits dvr; iso-surfaces move with the coarse levels' error, so the program uses
  // kIsoResampleMaxRadius for iso and mixed unless told otherwise.
  double resample_max_radius_cells = 8.0;

  // Transfer function (dvr, mixed; iso colours): a colormap name or a JSON file, with the field
  // mapped to t ∈ [0, 1] linearly or logarithmically over [range_min, range_max] (NaN = fit to
  // the particles' values in view — under log scale at most four decades below the maximum; in
  // iso mode, to the iso-values, so each surface gets its own colour). "auto": viridis, or, where
  // the range straddles 0 (min < 0 < max), the diverging kDivergingTf centred on 0 over a
  // symmetric range [−a, a] (the fitted ends widened to a = max(|min|, |max|)).
  std::string tf = "auto";
  bool log_scale = false;
  double range_min = std::numeric_limits<double>::quiet_NaN();
  double range_max = std::numeric_limits<double>::quiet_NaN();
  // The field's range over the original particles that a frame's representatives stand for (a
  // LOD store's coarse nodes in view, SourceFrame::coarse_value_min/max; NaN: none). A fitted
  // range spans it too: representatives average their originals' values (a Plummer core's
  // density is 2.5 times lower at λ = 4), and a range fitted to them alone would colour a coarse
  // cut, or a frame-time target's frame, unlike the exact one.
  double lod_value_min = std::numeric_limits<double>::quiet_NaN();
  double lod_value_max = std::numeric_limits<double>::quiet_NaN();
  // Emission-absorption (compositing.h): ε(s) = emission · α(t) · rgb(t), σ(s) = absorption · α(t),
  // σ in 1/length of the input. NaN absorption: the densest ray in view reaches optical depth
  // kDefaultOpticalDepth (opacity_length.h), estimated from the particles' volumes m/ρ and
  // opacities; without the density (or with nothing opaque in view), 4 / (far − near) (about e⁻⁴
  // through the range for an opaque transfer function). NaN emission = the absorption, so that
  // ε = σ·rgb: an opaque region shows its transfer-function colour and no pixel exceeds the
  // brightest colour.
  double emission = std::numeric_limits<double>::quiet_NaN();
  double absorption = std::numeric_limits<double>::quiet_NaN();

  // Iso-surfaces (iso, mixed): values of the field; each surface's opacity.
  std::vector<double> iso_values;
  double iso_opacity = 1.0;

  // Resolved (resolve_settings), not the user's: resample the coverage C = Σ (m/ρ) W beside the
  // field and fade opacities by it (compositing.h), so that empty space is transparent whatever
  // value the field's 0 maps to. True when the particles carry w = m/ρ and it matters: the
  // volume's opacity at field value 0 is non-zero (dvr, mixed), an iso-surface can cross into
  // empty space where it is not the field's natural floor (a signed field, or an iso value <= 0;
  // iso, mixed), or when normalising (the denominator is resampled anyway, and the normalised
  // field's hard edge at the support boundary then fades out). False: no extra work at all.
  bool coverage = false;

  // Early ray termination: a ray is done once its transmittance falls below this.
  double min_transmittance = 1e-3;
};

}  // namespace sphstream::runtime
