// What the volume-mode renderers of both grids share (slab_renderer.cpp, brick_renderer.cpp):
// the shaders' uniforms for the perspective grid and periodic box (common/grid.glsl), the
// transfer function (common/transfer.glsl) and the ray caster's compositing and iso settings;
// the particle arrays resample_scatter.comp reads; the ray state read back as the image.
#pragma once

#include <vector>

#include "runtime/core/image.h"
#include "runtime/core/periodic.h"
#include "runtime/core/perspective_grid.h"
#include "runtime/core/render_settings.h"
#include "runtime/core/view_particles.h"
#include "runtime/gl/gl_objects.h"
#include "runtime/gl/gl_program.h"

namespace sphstream::runtime::gl {

// u_grid, u_tan and the box uniforms of common/grid.glsl (the slice depths are an SSBO).
void set_grid_uniforms(const Program& prog, const PerspectiveGrid& grid, const ClipBox& clip);
// u_box, u_box_origin, u_box_axes and u_box_size: the periodic box that clips supports (the
// volume modes' grid.glsl, the column shaders).
void set_clip_box_uniforms(const Program& prog, const ClipBox& clip);
// The transfer function's sampler (unit 0), size and range mapping.
void set_tf_uniforms(const Program& prog, const RenderSettings& s);
// Depth spacing, emission/absorption, early termination and iso values of a ray caster.
void set_march_uniforms(const Program& prog, const PerspectiveGrid& grid, const RenderSettings& s,
                        const std::vector<float>& iso);

// Particle i as entry k of the scatter's arrays: pos_h (view x, y, z, h_eff) and weights (q, and
// w when the denominator is summed, else 0).
inline void pack_particle(const ViewParticles& p, const std::vector<double>& h, std::size_t i,
                          bool denominator, std::size_t k, float* pos_h, float* weights) {
  pos_h[4 * k + 0] = float(p.x[i]);
  pos_h[4 * k + 1] = float(p.y[i]);
  pos_h[4 * k + 2] = float(p.z[i]);
  pos_h[4 * k + 3] = float(h[i]);
  weights[2 * k + 0] = float(p.q[i]);
  weights[2 * k + 1] = denominator ? float(p.w[i]) : 0.0f;
}

// The ray state buffer (premultiplied rgb, opacity A = 1 − T per pixel: compositing.glsl says
// why A and not T) as the RGBA image.
void read_ray_image(const Buffer& ray_state, Image& image);

}  // namespace sphstream::runtime::gl
