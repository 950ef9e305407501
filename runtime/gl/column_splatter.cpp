// Column-mode splatting: host preparation (footprints, levels) and the GL passes.
#include "runtime/gl/column_splatter.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "runtime/core/line_integral.h"
#include "runtime/gl/particle_window.h"

namespace sphstream::runtime::gl {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Angular extent of a sphere (centre (a, z) in one view-space plane, radius rho, z > rho) as
// slopes m = a'/z' of its two tangent lines through the eye: (a − m z)² = rho² (1 + m²).
void tangent_slopes(double a, double z, double rho, double& lo, double& hi) {
  const double denom = z * z - rho * rho;
  const double root = rho * std::sqrt(std::max(0.0, a * a + denom));
  lo = (a * z - root) / denom;
  hi = (a * z + root) / denom;
}

struct Footprint {
  bool visible = false;
  bool clipped = false;  // support reaches outside [near, far] or outside the periodic box
  int level = 0;
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // base pixels, clipped to the image
};

Footprint footprint(double x, double y, double z, double rho, const Frame& f, int max_level) {
  Footprint fp;
  const Camera& cam = f.view.camera();
  const double W = cam.width, H = cam.height;
  if (z + rho <= f.depth.z_near || z - rho >= f.depth.z_far) return fp;  // outside [near, far]
  fp.clipped = z - rho < f.depth.z_near || z + rho > f.depth.z_far;
  // A support crossing a face of a periodic box is cut there: a sharp edge in the image, so it
  // is splatted at full resolution (a coarse level would blur the box's outline).
  const bool box_cut = f.particles.clip.enabled && f.particles.clip.crosses({x, y, z}, rho);
  fp.clipped = fp.clipped || box_cut;
  const double ty = f.view.tan_half_fov_y(), tx = ty * f.view.aspect();
  double r_px = 0.0;
  if (z > rho * (1.0 + 1e-9)) {
    double mx0, mx1, my0, my1;
    tangent_slopes(x, z, rho, mx0, mx1);
    tangent_slopes(y, z, rho, my0, my1);
    fp.x0 = (mx0 / tx + 1.0) * 0.5 * W;
    fp.x1 = (mx1 / tx + 1.0) * 0.5 * W;
    fp.y0 = (1.0 - my1 / ty) * 0.5 * H;  // image rows grow downwards
    fp.y1 = (1.0 - my0 / ty) * 0.5 * H;
    r_px = 0.5 * std::max(fp.x1 - fp.x0, fp.y1 - fp.y0);
    const double r_max = f.settings.splat_max_radius_px;
    if (r_max > 0.0 && r_px > r_max && !box_cut)
      fp.level = std::min(max_level, int(std::ceil(std::log2(r_px / r_max) - 1e-12)));
  } else {  // support contains the eye or crosses z = 0: whole image, exact at level 0
    fp.x0 = 0.0, fp.y0 = 0.0, fp.x1 = W, fp.y1 = H;
  }
  fp.x0 = std::max(fp.x0, 0.0), fp.y0 = std::max(fp.y0, 0.0);
  fp.x1 = std::min(fp.x1, W), fp.y1 = std::min(fp.y1, H);
  fp.visible = fp.x1 > fp.x0 && fp.y1 > fp.y0;
  return fp;
}

// Pixel centres c + 1/2 (level pixels) inside [a, b).
std::uint64_t centres_in(double a, double b) {
  const double n = std::ceil(b - 0.5) - std::ceil(a - 0.5);
  return n > 0 ? std::uint64_t(n) : 0;
}

int max_level_for(const Camera& cam) {
  int l = 0;
  while ((1 << (l + 1)) <= std::max(cam.width, cam.height)) ++l;
  return l;
}

}  // namespace

ColumnSplats prepare_column_splats(const Frame& frame) {
  const ViewParticles& p = frame.particles;
  const Camera& cam = frame.view.camera();
  const double kappa = 2.0 * frame.view.tan_half_fov_y() / cam.height;
  const int max_level = max_level_for(cam);
  const std::size_t n = p.size();
  std::vector<Footprint> fps(n);
  std::vector<double> hs(n);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n), [&](const auto& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      hs[i] = widened_h(p.h[i], p.z[i], kappa, frame.settings.min_h_cells);
      fps[i] = footprint(p.x[i], p.y[i], p.z[i], 2.0 * hs[i], frame, max_level);
    }
  });
  // Counting sort by bucket 2·level + clipped.
  const int buckets = 2 * (max_level + 1);
  auto bucket = [](const Footprint& fp) { return 2 * fp.level + (fp.clipped ? 1 : 0); };
  std::vector<std::size_t> count(buckets + 1, 0);
  for (const auto& fp : fps)
    if (fp.visible) ++count[bucket(fp) + 1];
  int levels = 1;
  for (int b = 0; b < buckets; ++b)
    if (count[b + 1]) levels = b / 2 + 1;
  for (int b = 0; b < buckets; ++b) count[b + 1] += count[b];
  ColumnSplats s;
  s.bucket_begin.assign(count.begin(), count.begin() + 2 * levels + 1);
  const std::size_t m = count[buckets];
  s.pos_h.resize(4 * m);
  s.box.resize(4 * m);
  s.q.resize(m);
  std::vector<std::size_t> next(count.begin(), count.end() - 1);
  for (std::size_t i = 0; i < n; ++i) {
    const Footprint& fp = fps[i];
    if (!fp.visible) continue;
    const std::size_t k = next[bucket(fp)]++;
    const double inv = 1.0 / double(1 << fp.level);
    const float pos[4] = {float(p.x[i]), float(p.y[i]), float(p.z[i]), float(hs[i])};
    const double b[4] = {fp.x0 * inv, fp.y0 * inv, fp.x1 * inv, fp.y1 * inv};
    for (int c = 0; c < 4; ++c) {
      s.pos_h[4 * k + c] = pos[c];
      s.box[4 * k + c] = float(b[c]);
    }
    s.q[k] = float(p.q[i]);
    s.pairs += centres_in(b[0], b[2]) * centres_in(b[1], b[3]);
  }
  return s;
}

Image render_column(RenderContext& rc, const Frame& frame, RenderStats& stats) {
  const Camera& cam = frame.view.camera();
  Image image(cam.width, cam.height, 1);
  if (frame.depth.empty || frame.particles.size() == 0) return image;

  auto t0 = Clock::now();
  const ColumnSplats splats = prepare_column_splats(frame);
  stats.stage_seconds["prepare"] = seconds_since(t0);
  stats.particle_pixel_pairs = splats.pairs;
  stats.extra["splat_levels"] = splats.levels();
  if (splats.size() == 0) return image;

  t0 = Clock::now();
  const LineIntegralTextures& tables = rc.line_integral(frame.settings.kernel);
  const int levels = splats.levels();
  std::vector<Texture> level_tex(levels);
  std::vector<Framebuffer> fbo(levels);
  std::vector<int> lw(levels), lh(levels);
  for (int l = 0; l < levels; ++l) {
    lw[l] = (cam.width + (1 << l) - 1) >> l;
    lh[l] = (cam.height + (1 << l) - 1) >> l;
    level_tex[l] = make_texture_2d(GL_R32F, lw[l], lh[l], GL_RED, nullptr, &rc.tally(), 4);
    GLuint id = 0;
    glCreateFramebuffers(1, &id);
    fbo[l].adopt(id, 0, nullptr);
    glNamedFramebufferTexture(id, GL_COLOR_ATTACHMENT0, level_tex[l].id(), 0);
    const float zero = 0.0f;
    glClearNamedFramebufferfv(id, GL_COLOR, 0, &zero);
  }
  ParticleWindow window(
      {{0, 4, splats.pos_h.data()}, {1, 4, splats.box.data()}, {2, 1, splats.q.data()}},
      splats.size(), &rc.tally());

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
    const ClipBox& box = frame.particles.clip;
    glUniform1i(prog->uniform("u_box"), box.enabled ? 1 : 0);
    glUniform3f(prog->uniform("u_box_origin"), float(box.origin.x), float(box.origin.y),
                float(box.origin.z));
    const float axes[9] = {float(box.axis[0].x), float(box.axis[0].y), float(box.axis[0].z),
                           float(box.axis[1].x), float(box.axis[1].y), float(box.axis[1].z),
                           float(box.axis[2].x), float(box.axis[2].y), float(box.axis[2].z)};
    glUniformMatrix3fv(prog->uniform("u_box_axes"), 1, GL_FALSE, axes);
    glUniform1f(prog->uniform("u_box_size"), float(box.size));
  }
  glBindTextureUnit(0, tables.full.id());
  glBindTextureUnit(1, tables.partial.id());
  glBindVertexArray(rc.empty_vao());
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_CULL_FACE);
  glEnable(GL_BLEND);
  glBlendEquation(GL_FUNC_ADD);
  glBlendFunc(GL_ONE, GL_ONE);

  for (std::size_t c = 0; c < splats.size(); c += window.capacity()) {
    const std::size_t e = std::min(splats.size(), c + window.capacity());
    const std::size_t offset = window.bind(c, e);
    for (int bk = 0; bk < 2 * levels; ++bk) {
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
      glDrawArrays(GL_TRIANGLES, 0, GLsizei(6 * (b - a)));
    }
  }
  if (levels > 1) {
    const Program& up = rc.programs().get({"splat_upsample.vert", "splat_upsample.frag"});
    up.use();
    glBindFramebuffer(GL_FRAMEBUFFER, fbo[0].id());
    glViewport(0, 0, lw[0], lh[0]);
    glUniform1i(up.uniform("u_level"), 0);
    for (int l = 1; l < levels; ++l) {
      if (splats.bucket_begin[2 * l] == splats.bucket_begin[2 * l + 2]) continue;
      glBindTextureUnit(0, level_tex[l].id());
      glUniform1f(up.uniform("u_inv_scale"), 1.0f / float(1 << l));
      glUniform2f(up.uniform("u_level_size"), float(lw[l]), float(lh[l]));
      glDrawArrays(GL_TRIANGLES, 0, 3);
    }
  }
  glDisable(GL_BLEND);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  glFinish();
  rc.egl().check("column splatting");
  stats.stage_seconds["upload"] = window.upload_seconds();
  stats.stage_seconds["splat"] = seconds_since(t0) - window.upload_seconds();

  t0 = Clock::now();
  glGetTextureImage(level_tex[0].id(), 0, GL_RED, GL_FLOAT,
                    GLsizei(image.pixels.size() * sizeof(float)), image.pixels.data());
  rc.egl().check("column readback");
  // A column density is a sum of non-negative terms: what float rounding of the blended levels
  // leaves below 0 (-1e-11 against a peak of 2e-4) is 0. NaN stays NaN, for the caller to refuse.
  for (float& v : image.pixels) v = v < 0.0f ? 0.0f : v;
  stats.stage_seconds["readback"] = seconds_since(t0);
  return image;
}

}  // namespace sphstream::runtime::gl
