// Uniforms the volume-mode shaders of both grids share (slab_renderer.cpp, brick_renderer.cpp):
// the perspective grid and periodic box (common/grid.glsl), the transfer function
// (common/transfer.glsl) and the ray caster's compositing and iso settings.
#pragma once

#include <vector>

#include "runtime/core/periodic.h"
#include "runtime/core/perspective_grid.h"
#include "runtime/core/render_settings.h"
#include "runtime/gl/gl_program.h"

namespace sphstream::runtime::gl {

// u_grid, u_tan and the box uniforms of common/grid.glsl (the slice depths are an SSBO).
void set_grid_uniforms(const Program& prog, const PerspectiveGrid& grid, const ClipBox& clip);
// The transfer function's sampler (unit 0), size and range mapping.
void set_tf_uniforms(const Program& prog, const RenderSettings& s);
// Depth spacing, emission/absorption, early termination and iso values of a ray caster.
void set_march_uniforms(const Program& prog, const PerspectiveGrid& grid, const RenderSettings& s,
                        const std::vector<float>& iso);

}  // namespace sphstream::runtime::gl
