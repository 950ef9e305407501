// Ray marching through the bricks of the data-adaptive grid (brick_grid.h), the formulas both
// renderers use (shaders/raymarch_bricks.comp mirrors them).
//
// Ray (i, j) crosses the bricks of its tile front to back. In a brick of level L (lateral step
// st = 2^L, depth step sz = BrickGrid::depth_step(L), finer than st by depth_finer levels, at
// most every slice) it takes samples at the lattice slices k = k0 + m·sz, m = 0 … S/sz (stopping
// after the first segment that reaches slice slices − 1), each the bilinear interpolant of the
// brick's lattice at
// ((i − 16tx)/st, (j − 16ty)/st); the field is num/den of the interpolated sums when normalising.
// Segments [k − sz, k] are composited as compositing.h does for the full grid (coverage fade and
// Blinn–Phong included), with length |d|·(z(k) − z(k − st)); empty bricks are skipped (the field is
// 0 on them, faces included, so a ray re-enters the next brick at its own first sample without a
// gap).
//
// Iso normals are evaluated only where a segment crosses an iso value (no gradients elsewhere):
// at fraction f between samples a = k − sz and b = k, the index-space gradient is
//     g_i = (1 − f)·D_i(a) + f·D_i(b),  D_i(k) = (F(i + st, j, k) − F(i − st, j, k)) / (2 st)
// (one-sided where i ± st leaves the padded grid), g_j likewise, and g_k the same blend of the
// depth differences (s(k + sz) − s(k − sz))/(2 sz) of the ray's samples (one-sided at the brick's
// near and far faces), all as the full grid's central differences are at level 0; mapped to view
// space through J^{-T} at
// (i, j, a + f·sz). F(x) is the adaptive field at any point of the slab: the interpolant of the
// brick containing x (0 in an empty brick).
#pragma once

#include <algorithm>
#include <cmath>

#include "runtime/core/brick_grid.h"

namespace sphstream::runtime {

// Local lattice coordinate of full-resolution index x in a brick starting at `origin` with step
// st and `cells` cells, as cell index c ∈ [0, cells − 1] and fraction t ∈ [0, 1].
inline void lattice_coordinate(double x, int origin, int st, int cells, int& c, double& t) {
  const double u = (x - origin) / st;
  c = std::clamp(int(std::floor(u)), 0, cells - 1);
  t = std::clamp(u - c, 0.0, 1.0);
}

// Tile of full-resolution index x (clamped to the grid's tiles).
inline int tile_of_index(double x, int tiles) {
  return std::clamp(int(std::floor(x / BrickGrid::kTile)), 0, tiles - 1);
}

}  // namespace sphstream::runtime
