// Column mode on the GPU: no 3D grid. Each particle's exact line integral (LineIntegralTable,
// clipped to [near, far] with the partial table) is splatted into an R32F image with additive
// blending, evaluated at the pixel-centre rays.
// The 2D level of detail and the footprints are column_splats.h's, shared with the CPU renderer.
#pragma once

#include "runtime/core/column_splats.h"
#include "runtime/core/image.h"
#include "runtime/core/renderer.h"
#include "runtime/gl/render_context.h"

namespace sphstream::runtime::gl {

Image render_column(RenderContext& rc, const Frame& frame, RenderStats& stats);

}  // namespace sphstream::runtime::gl
