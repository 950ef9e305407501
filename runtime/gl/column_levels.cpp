// The column mode's level images and passes (column_levels.h).
#include "runtime/gl/column_levels.h"

#include <algorithm>

#include "runtime/core/column_splats.h"
#include "runtime/core/line_integral.h"
#include "runtime/core/stage_timer.h"
#include "runtime/gl/volume_uniforms.h"

namespace sphstream::runtime::gl {

ColumnLevels::ColumnLevels(RenderContext& rc, const Frame& frame) : rc_(rc), frame_(frame) {
  const Camera& cam = frame.view.camera();
  programs_[0] =
      &rc.programs().get({"splat_column.vert", "splat_column.frag"}, "#define CLIPPED 0\n");
  programs_[1] =
      &rc.programs().get({"splat_column.vert", "splat_column.frag"}, "#define CLIPPED 1\n");
  const double ty = frame.view.tan_half_fov_y();
  for (const Program* prog : programs_) {
    prog->use();
    glUniform2f(prog->uniform("u_base_size"), float(cam.width), float(cam.height));
    glUniform2f(prog->uniform("u_tan"), float(ty * frame.view.aspect()), float(ty));
    glUniform2f(prog->uniform("u_depth"), float(frame.depth.z_near), float(frame.depth.z_far));
    glUniform1f(prog->uniform("u_full_size"), float(LineIntegralTable::kFullSize));
    glUniform2f(prog->uniform("u_partial_size"), float(LineIntegralTable::kPartialCols),
                float(LineIntegralTable::kPartialRows));
    glUniform1i(prog->uniform("u_full"), 0);
    glUniform1i(prog->uniform("u_partial"), 1);
    const ClipBox& box = frame.clip();
    set_clip_box_uniforms(*prog, box);
  }
}

// Level l's image, made when a part first reaches it.
void ColumnLevels::add_level() {
  const Camera& cam = frame_.view.camera();
  const int l = levels();
  w_.push_back(level_size(cam.width, l));
  h_.push_back(level_size(cam.height, l));
  tex_.push_back(make_texture_2d(GL_R32F, w_[l], h_[l], GL_RED, nullptr, &rc_.tally(), 4));
  GLuint id = 0;
  glCreateFramebuffers(1, &id);
  fbo_.emplace_back();
  fbo_.back().adopt(id, 0, nullptr);
  glNamedFramebufferTexture(id, GL_COLOR_ATTACHMENT0, tex_[l].id(), 0);
  const float zero = 0.0f;
  glClearNamedFramebufferfv(id, GL_COLOR, 0, &zero);
}

void ColumnLevels::draw(int levels, const std::vector<std::size_t>& bucket_begin, std::size_t a,
                        std::size_t b, std::size_t first, std::size_t offset) {
  while (this->levels() < levels) add_level();
  const LineIntegralTextures& tables = rc_.line_integral(frame_.settings.kernel);
  glBindTextureUnit(0, tables.full.id());
  glBindTextureUnit(1, tables.partial.id());
  glBindVertexArray(rc_.empty_vao());
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_CULL_FACE);
  glEnable(GL_BLEND);
  glBlendEquation(GL_FUNC_ADD);
  glBlendFunc(GL_ONE, GL_ONE);
  for (int bk = 0; bk < 2 * levels; ++bk) {
    const std::size_t lo = std::max(a, bucket_begin[bk]), hi = std::min(b, bucket_begin[bk + 1]);
    if (lo >= hi) continue;
    const int l = bk / 2;
    const Program& prog = *programs_[bk % 2];
    prog.use();
    glBindFramebuffer(GL_FRAMEBUFFER, fbo_[l].id());
    glViewport(0, 0, w_[l], h_[l]);
    glUniform1i(prog.uniform("u_first"), GLint(offset + (lo - first)));
    glUniform2f(prog.uniform("u_level_size"), float(w_[l]), float(h_[l]));
    glUniform1f(prog.uniform("u_scale"), float(1 << l));
    glUniform1f(prog.uniform("u_margin"), float(level_margin(l)));
    glDrawArrays(GL_TRIANGLES, 0, GLsizei(6 * (hi - lo)));
  }
}

Image ColumnLevels::finish(const std::vector<bool>& used_from, RenderStats& stats) {
  const Camera& cam = frame_.view.camera();
  Image image(cam.width, cam.height, 1);
  if (tex_.empty()) return image;
  auto t0 = Clock::now();
  if (levels() > 1) {
    // From the coarsest level down, each level (with what the levels above it added) blended
    // into the next finer one (column_splats.h); levels with nothing at or above them skipped.
    // A level is sampled only once it is no longer the framebuffer's attachment.
    const Program& up = rc_.programs().get({"splat_upsample.vert", "splat_upsample.frag"});
    up.use();
    glUniform1i(up.uniform("u_level"), 0);
    glBindVertexArray(rc_.empty_vao());
    glEnable(GL_BLEND);
    glBlendFunc(GL_ONE, GL_ONE);
    for (int l = levels() - 1; l >= 1; --l) {
      if (!used_from[l]) continue;
      glBindFramebuffer(GL_FRAMEBUFFER, fbo_[l - 1].id());
      glViewport(0, 0, w_[l - 1], h_[l - 1]);
      glBindTextureUnit(0, tex_[l].id());
      glUniform2f(up.uniform("u_level_size"), float(w_[l]), float(h_[l]));
      glUniform1f(up.uniform("u_offset"), float(upsample_offset(l)));
      glDrawArrays(GL_TRIANGLES, 0, 3);
    }
  }
  glDisable(GL_BLEND);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  glFinish();
  rc_.egl().check("column splatting");
  stats.stage_seconds["splat"] += seconds_since(t0);

  t0 = Clock::now();
  glGetTextureImage(tex_[0].id(), 0, GL_RED, GL_FLOAT, GLsizei(image.pixels.size() * sizeof(float)),
                    image.pixels.data());
  rc_.egl().check("column readback");
  // A column density is a sum of non-negative terms: what float rounding of the blended levels
  // leaves below 0 (-1e-11 against a peak of 2e-4) is 0. NaN stays NaN, for the caller to refuse.
  for (float& v : image.pixels) v = v < 0.0f ? 0.0f : v;
  stats.stage_seconds["readback"] = seconds_since(t0);
  return image;
}

}  // namespace sphstream::runtime::gl
