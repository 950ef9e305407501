// dvr, iso and mixed on the CPU: the data-adaptive grid (brick_grid.h) resampled slab by slab in
// float (cpu_bricks.h), each slab's rays marched through their tile's brick as brick_march.h
// says, and composited in double as compositing.h does (segment_compositing.h, the reference's
// own code). Screen tiles of 16 × 16 rays (one brick each per slab) are TBB tasks. Only the
// adaptive grid is drawn (settings.grid == GridKind::Adaptive).
#pragma once

#include "runtime/core/image.h"
#include "runtime/core/renderer.h"

namespace sphstream::runtime::cpu {

// Requires !frame.depth.empty; RGBA.
Image render_volume(const Frame& frame, RenderStats& stats);

}  // namespace sphstream::runtime::cpu
