// Slab pipeline of the dvr / iso / mixed modes (DESIGN.md "Pipeline"): the perspective grid
// PerspectiveGrid(view, near, far) is processed in slabs of slab_slices slices, front to back.
// Per slab:
//   1. candidates: particles sorted once by the front of their support (z − 2h_eff); a slab's
//      candidates are a contiguous range of that order (prefix maximum of z + 2h_eff bounds its
//      start), further culled per slice in the shader;
//   2. resample (resample_scatter.comp): the kernels at the true vertex positions, atomic float
//      adds into SSBOs num/den, [slice][row][column];
//   3. ray-cast (raymarch_slab.comp): composite the slab's segments per column, carrying ray
//      state (colour, T, last vertex value + gradient) between slabs; count rays still active.
// 3D level of detail (RenderSettings::resample_max_radius_cells = R_max > 0): a particle whose
// support radius spans more than R_max lateral cells at the far side of its support is resampled
// at level L >= 1 (smallest L with radius <= R_max·2^L cells): into a lattice of every 2^L-th
// column, row and slice of the slab, vertex-aligned with it (lattice vertex (I, J, K) = grid
// vertex (2^L I, 2^L J, k0 + 2^L K), at its true view-space position) and one vertex beyond the
// last column / row / slice where 2^L does not divide the span, so that it covers the slab's
// first and last slice and the image edges. After the scatter, lod_upsample.comp adds each
// level's trilinear interpolant into the next finer one, down to num/den, before the ray cast.
// R_max = 0: every particle at level 0, exactly the resampling above. resample_slices() applies
// the frame's setting too, so tests measure the level of detail on the field itself.
// Slabs after the one that leaves no active ray are skipped. Gradients (one halo slice behind the
// slab) only for iso/mixed. Slabs are limited so that num/den each fit one SSBO block.
#pragma once

#include "runtime/core/grid_samples.h"
#include "runtime/core/image.h"
#include "runtime/core/perspective_grid.h"
#include "runtime/core/renderer.h"
#include "runtime/gl/render_context.h"

namespace sphstream::runtime::gl {

Image render_slabs(RenderContext& rc, const Frame& frame, RenderStats& stats);

GridSamples resample_slices(RenderContext& rc, const Frame& frame, const PerspectiveGrid& grid,
                            int k0, int k1);

}  // namespace sphstream::runtime::gl
