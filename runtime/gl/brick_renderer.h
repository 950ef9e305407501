// dvr / iso / mixed on the data-adaptive grid (RenderSettings::grid == Adaptive; brick_grid.h),
// slab by slab, front to back. Per slab:
//   1. the particles reaching bricks of level L (BrickGrid::level_mask) are scattered into the
//      slab's level-L lattice (resample_scatter.comp with the level's offset and step), for every
//      level present; empty bricks receive nothing, and a slab whose bricks are all empty is
//      skipped outright;
//   2. stitch_bricks.comp: near faces from the previous slab's far face, lateral seams from the
//      coarsest level down, then this slab's far face for the next one;
//   3. raymarch_bricks.comp: per pixel, the tile's brick at its lattice, normals only at iso
//      crossings; rays that are done stop, and slabs after the one leaving no active ray are
//      skipped.
// The CPU reference of exactly this discretisation is runtime/reference/reference_adaptive.cpp.
#pragma once

#include "runtime/core/image.h"
#include "runtime/core/renderer.h"
#include "runtime/gl/render_context.h"

namespace sphstream::runtime::gl {

Image render_bricks(RenderContext& rc, const Frame& frame, RenderStats& stats);

}  // namespace sphstream::runtime::gl
