// Column mode on the CPU: each particle's exact line integral of the kernel along the rays through
// the pixel centres of its level (column_splats.h), as the GL renderer's splat_column.frag
// evaluates it (f(b) by polynomials in b² that follow the GL renderer's float table to 6e-7 of
// f(0), column_kernel.h; supports clipped by near, far or a box by the same partial-integral
// table, interpolated bilinearly as GL samples it), summed per level in screen tiles
// of kColumnTile × kColumnTile level pixels (one TBB task each, particles in a fixed order, so the
// image does not depend on the thread count), then each coarser level added to level 0 by cubic
// convolution, centre-aligned and clamped to the edge (splat_upsample.frag).
#pragma once

#include "runtime/core/column_splats.h"
#include "runtime/core/image.h"
#include "runtime/core/renderer.h"

namespace sphstream::runtime::cpu {

// The order prepare_column_splats gives each bucket's splats, so that a tile reads them in a run.
inline constexpr int kColumnTile = kSplatOrderTile;

Image render_column(const Frame& frame, RenderStats& stats);

}  // namespace sphstream::runtime::cpu
