// Column-mode splatting: the GL passes over the host preparation of column_splats.h.
#include "runtime/gl/column_splatter.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "runtime/core/column_lod_error.h"
#include "runtime/core/column_splats.h"
#include "runtime/core/line_integral.h"
#include "runtime/core/stage_timer.h"
#include "runtime/gl/particle_window.h"

namespace sphstream::runtime::gl {

Image render_column(RenderContext& rc, const Frame& frame, RenderStats& stats,
                    std::size_t part_size) {
  const Camera& cam = frame.view.camera();
  Image image(cam.width, cam.height, 1);
  if (frame.depth.empty || frame.in_view() == 0) return image;

  const LineIntegralTextures& tables = rc.line_integral(frame.settings.kernel);
  const Program* programs[2] = {
      &rc.programs().get({"splat_column.vert", "splat_column.frag"}, "#define CLIPPED 0\n"),
      &rc.programs().get({"splat_column.vert", "splat_column.frag"}, "#define CLIPPED 1\n")};
  const double ty = frame.view.tan_half_fov_y();
  for (const Program* prog : programs) {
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
    glUniform1i(prog->uniform("u_box"), box.enabled ? 1 : 0);
    glUniform3f(prog->uniform("u_box_origin"), float(box.origin.x), float(box.origin.y),
                float(box.origin.z));
    const float axes[9] = {float(box.axis[0].x), float(box.axis[0].y), float(box.axis[0].z),
                           float(box.axis[1].x), float(box.axis[1].y), float(box.axis[1].z),
                           float(box.axis[2].x), float(box.axis[2].y), float(box.axis[2].z)};
    glUniformMatrix3fv(prog->uniform("u_box_axes"), 1, GL_FALSE, axes);
    glUniform1f(prog->uniform("u_box_size"), float(box.size));
  }

  // Level l's image, made when a part first reaches it.
  std::vector<Texture> level_tex;
  std::vector<Framebuffer> fbo;
  std::vector<int> lw, lh;
  auto add_level = [&] {
    const int l = int(level_tex.size());
    lw.push_back(level_size(cam.width, l));
    lh.push_back(level_size(cam.height, l));
    level_tex.push_back(make_texture_2d(GL_R32F, lw[l], lh[l], GL_RED, nullptr, &rc.tally(), 4));
    GLuint id = 0;
    glCreateFramebuffers(1, &id);
    fbo.emplace_back();
    fbo.back().adopt(id, 0, nullptr);
    glNamedFramebufferTexture(id, GL_COLOR_ATTACHMENT0, level_tex[l].id(), 0);
    const float zero = 0.0f;
    glClearNamedFramebufferfv(id, GL_COLOR, 0, &zero);
  };
  double upload = 0.0, splat = 0.0;
  // Draws one part's splats, bucket by bucket, through a window of their arrays.
  auto draw_part = [&](const ColumnSplats& splats) {
    const auto t0 = Clock::now();
    while (int(level_tex.size()) < splats.levels()) add_level();
    glBindTextureUnit(0, tables.full.id());
    glBindTextureUnit(1, tables.partial.id());
    glBindVertexArray(rc.empty_vao());
    glDisable(GL_DEPTH_TEST);
    glDisable(GL_CULL_FACE);
    glEnable(GL_BLEND);
    glBlendEquation(GL_FUNC_ADD);
    glBlendFunc(GL_ONE, GL_ONE);
    ParticleWindow window(
        {{0, 4, splats.pos_h.data()}, {1, 4, splats.box.data()}, {2, 1, splats.q.data()}},
        splats.size(), &rc.tally());
    for (std::size_t c = 0; c < splats.size(); c += window.capacity()) {
      const std::size_t e = std::min(splats.size(), c + window.capacity());
      const std::size_t offset = window.bind(c, e);
      for (int bk = 0; bk < 2 * splats.levels(); ++bk) {
        const std::size_t a = std::max(c, splats.bucket_begin[bk]);
        const std::size_t b = std::min(e, splats.bucket_begin[bk + 1]);
        if (a >= b) continue;
        const int l = bk / 2;
        const Program& prog = *programs[bk % 2];
        prog.use();
        glBindFramebuffer(GL_FRAMEBUFFER, fbo[l].id());
        glViewport(0, 0, lw[l], lh[l]);
        glUniform1i(prog.uniform("u_first"), GLint(offset + (a - c)));
        glUniform2f(prog.uniform("u_level_size"), float(lw[l]), float(lh[l]));
        glUniform1f(prog.uniform("u_scale"), float(1 << l));
        glUniform1f(prog.uniform("u_margin"), float(level_margin(l)));
        glDrawArrays(GL_TRIANGLES, 0, GLsizei(6 * (b - a)));
      }
    }
    // The window's buffers are freed with it: the draws that read them must be queued first
    // (GL keeps a deleted buffer alive for the commands already issued).
    upload += window.upload_seconds();
    splat += seconds_since(t0) - window.upload_seconds();
  };
  const ColumnPartTotals totals = prepare_column_parts(frame, part_size, stats, draw_part);
  if (level_tex.empty()) return image;

  auto t0 = Clock::now();
  const int levels = int(level_tex.size());
  if (levels > 1) {
    // From the coarsest level down, each level (with what the levels above it added) blended
    // into the next finer one (column_splats.h); levels with nothing at or above them skipped.
    // A level is sampled only once it is no longer the framebuffer's attachment.
    const Program& up = rc.programs().get({"splat_upsample.vert", "splat_upsample.frag"});
    up.use();
    glUniform1i(up.uniform("u_level"), 0);
    for (int l = levels - 1; l >= 1; --l) {
      if (!totals.used_from(l)) continue;
      glBindFramebuffer(GL_FRAMEBUFFER, fbo[l - 1].id());
      glViewport(0, 0, lw[l - 1], lh[l - 1]);
      glBindTextureUnit(0, level_tex[l].id());
      glUniform2f(up.uniform("u_level_size"), float(lw[l]), float(lh[l]));
      glUniform1f(up.uniform("u_offset"), float(upsample_offset(l)));
      glDrawArrays(GL_TRIANGLES, 0, 3);
    }
  }
  glDisable(GL_BLEND);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  glFinish();
  rc.egl().check("column splatting");
  stats.stage_seconds["upload"] = upload;
  stats.stage_seconds["splat"] = splat + seconds_since(t0);

  t0 = Clock::now();
  glGetTextureImage(level_tex[0].id(), 0, GL_RED, GL_FLOAT,
                    GLsizei(image.pixels.size() * sizeof(float)), image.pixels.data());
  rc.egl().check("column readback");
  // A column density is a sum of non-negative terms: what float rounding of the blended levels
  // leaves below 0 (-1e-11 against a peak of 2e-4) is 0. NaN stays NaN, for the caller to refuse.
  for (float& v : image.pixels) v = v < 0.0f ? 0.0f : v;
  stats.stage_seconds["readback"] = seconds_since(t0);
  stats.extra["lod_error_estimate"] = column_lod_error_estimate(totals.lod_error2, frame, image);
  return image;
}

}  // namespace sphstream::runtime::gl
