// RenderContext: shared GL resources of a GlRenderer (see render_context.h).
#include "runtime/gl/render_context.h"

#include "runtime/core/line_integral.h"

namespace sphstream::runtime::gl {

namespace {

void set_linear_clamp(GLuint tex) {
  glTextureParameteri(tex, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTextureParameteri(tex, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTextureParameteri(tex, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTextureParameteri(tex, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
}

}  // namespace

Texture make_texture_1d(GLenum internal, int width, GLenum format, const float* data,
                        GpuMemoryTally* tally, int bytes_per_texel) {
  GLuint id = 0;
  glCreateTextures(GL_TEXTURE_1D, 1, &id);
  glTextureStorage1D(id, 1, internal, width);
  if (data) glTextureSubImage1D(id, 0, 0, width, format, GL_FLOAT, data);
  set_linear_clamp(id);
  Texture t;
  t.adopt(id, std::uint64_t(width) * bytes_per_texel, tally);
  return t;
}

Texture make_texture_2d(GLenum internal, int width, int height, GLenum format, const float* data,
                        GpuMemoryTally* tally, int bytes_per_texel) {
  GLuint id = 0;
  glCreateTextures(GL_TEXTURE_2D, 1, &id);
  glTextureStorage2D(id, 1, internal, width, height);
  if (data) glTextureSubImage2D(id, 0, 0, 0, width, height, format, GL_FLOAT, data);
  set_linear_clamp(id);
  Texture t;
  t.adopt(id, std::uint64_t(width) * height * bytes_per_texel, tally);
  return t;
}

RenderContext::RenderContext(EglContext& egl) : egl_(egl) {
  glCreateVertexArrays(1, &vao_);
  atomic_float_ = egl.has_extension("GL_NV_shader_atomic_float");
  glGetIntegerv(GL_MAX_SHADER_STORAGE_BLOCK_SIZE, &max_ssbo_block_);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
}

const Buffer& RenderContext::scratch(const std::string& role, std::size_t bytes) {
  Buffer& b = scratch_[role];
  if (!b || b.bytes() < bytes) b = make_buffer(bytes, &tally_);
  return b;
}

RenderContext::~RenderContext() {
  if (vao_) glDeleteVertexArrays(1, &vao_);
}

const LineIntegralTextures& RenderContext::line_integral(KernelType kernel) {
  auto it = tables_.find(kernel);
  if (it != tables_.end()) return it->second;
  const LineIntegralTable& table = LineIntegralTable::get(kernel);
  LineIntegralTextures t;
  t.full = make_texture_1d(GL_R32F, LineIntegralTable::kFullSize, GL_RED,
                           table.full_samples().data(), &tally_, 4);
  t.partial =
      make_texture_2d(GL_R32F, LineIntegralTable::kPartialCols, LineIntegralTable::kPartialRows,
                      GL_RED, table.partial_samples().data(), &tally_, 4);
  return tables_.emplace(kernel, std::move(t)).first->second;
}

}  // namespace sphstream::runtime::gl
