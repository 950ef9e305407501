// Shared uniforms of the volume-mode shaders (volume_uniforms.h).
#include "runtime/gl/volume_uniforms.h"

#include <cmath>
#include <vector>

#include "runtime/core/transfer_function.h"

namespace sphstream::runtime::gl {

void set_grid_uniforms(const Program& prog, const PerspectiveGrid& grid, const ClipBox& clip) {
  glUniform2i(prog.uniform("u_grid"), grid.columns(), grid.rows());
  // tan_x = u at the right image edge (i = columns − ½), tan_y = v at the top edge (j = −½).
  glUniform2f(prog.uniform("u_tan"), float(grid.u(grid.columns() - 0.5)), float(grid.v(-0.5)));
  set_clip_box_uniforms(prog, clip);
}

void set_clip_box_uniforms(const Program& prog, const ClipBox& clip) {
  glUniform1i(prog.uniform("u_box"), clip.enabled ? 1 : 0);
  glUniform3f(prog.uniform("u_box_origin"), float(clip.origin.x), float(clip.origin.y),
              float(clip.origin.z));
  const float axes[9] = {float(clip.axis[0].x), float(clip.axis[0].y), float(clip.axis[0].z),
                         float(clip.axis[1].x), float(clip.axis[1].y), float(clip.axis[1].z),
                         float(clip.axis[2].x), float(clip.axis[2].y), float(clip.axis[2].z)};
  glUniformMatrix3fv(prog.uniform("u_box_axes"), 1, GL_FALSE, axes);
  glUniform1f(prog.uniform("u_box_size"), float(clip.size));
}

void set_tf_uniforms(const Program& prog, const RenderSettings& s) {
  glUniform1i(prog.uniform("u_tf"), 0);
  glUniform1i(prog.uniform("u_tf_size"), TransferFunction::kBakedSize);
  glUniform1i(prog.uniform("u_tf_log"), s.log_scale ? 1 : 0);
  const double lo = s.log_scale ? std::log10(s.range_min) : s.range_min;
  const double hi = s.log_scale ? std::log10(s.range_max) : s.range_max;
  glUniform1f(prog.uniform("u_tf_offset"), float(lo));
  glUniform1f(prog.uniform("u_tf_scale"), float(1.0 / (hi - lo)));
}

void set_march_uniforms(const Program& prog, const PerspectiveGrid& grid, const RenderSettings& s,
                        const std::vector<float>& iso) {
  glUniform1i(prog.uniform("u_slices"), grid.slices());
  glUniform1f(prog.uniform("u_log_ratio"), float(std::log(grid.ratio())));
  glUniform1f(prog.uniform("u_z_uniform"), float(grid.z_uniform()));
  glUniform1f(prog.uniform("u_delta"), float(grid.uniform_spacing()));
  glUniform1f(prog.uniform("u_emission"), float(s.emission));
  glUniform1f(prog.uniform("u_absorption"), float(s.absorption));
  glUniform1f(prog.uniform("u_min_transmittance"), float(s.min_transmittance));
  glUniform1i(prog.uniform("u_iso_count"), GLint(iso.size()));
  if (!iso.empty()) glUniform1fv(prog.uniform("u_iso"), GLsizei(iso.size()), iso.data());
  glUniform1f(prog.uniform("u_iso_opacity"), float(s.iso_opacity));
}

void read_ray_image(const Buffer& ray_state, Image& image) {
  const std::size_t rays = std::size_t(image.width) * image.height;
  std::vector<float> state(rays * 4);
  glGetNamedBufferSubData(ray_state.id(), 0, GLsizeiptr(state.size() * sizeof(float)),
                          state.data());
  for (std::size_t r = 0; r < rays; ++r) {
    for (int c = 0; c < 3; ++c) image.pixels[4 * r + c] = state[4 * r + c];
    image.pixels[4 * r + 3] = state[4 * r + 3];  // the opacity (compositing.glsl)
  }
}

}  // namespace sphstream::runtime::gl
