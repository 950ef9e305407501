// Column mode on the GPU: no 3D grid. Each particle's exact line integral (LineIntegralTable,
// clipped to [near, far] with the partial table) is splatted into an R32F image with additive
// blending, evaluated at the pixel-centre rays.
// The 2D level of detail and the footprints are column_splats.h's, shared with the CPU renderer.
#pragma once

#include <cstddef>

#include "runtime/core/column_splats.h"
#include "runtime/core/image.h"
#include "runtime/core/renderer.h"
#include "runtime/gl/render_context.h"

namespace sphstream::runtime::gl {

// The frame prepared and drawn in parts of part_size particles (column_splats.h's kColumnPart):
// each part's splats go up through a window of their own and are drawn before the next part is
// prepared into the same host memory, so neither the host nor the GPU holds more than a part's.
Image render_column(RenderContext& rc, const Frame& frame, RenderStats& stats,
                    std::size_t part_size = kColumnPart);

}  // namespace sphstream::runtime::gl
