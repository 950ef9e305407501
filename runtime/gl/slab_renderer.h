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
