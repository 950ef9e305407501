// The CPU reference's render modes, one function each (reference_column.cpp,
// reference_raycast.cpp); ReferenceRenderer::render dispatches to them.
#pragma once

#include "runtime/core/renderer.h"

namespace sphstream::runtime {

// Column density image (1 channel). Requires !frame.depth.empty.
RenderResult render_column_reference(const Frame& frame);
// dvr / iso / mixed RGBA image. Requires !frame.depth.empty.
RenderResult render_volume_reference(const Frame& frame);
// The same on the data-adaptive grid (settings.grid == Adaptive; reference_adaptive.cpp).
RenderResult render_adaptive_reference(const Frame& frame);

}  // namespace sphstream::runtime
