// RenderContext: the GL state one GlRenderer shares between its passes (column splatting, slab
// resampling and ray casting): the EGL context, compiled programs, the GPU-memory tally, an empty
// vertex array for attribute-less draws, and per-kernel lookup tables uploaded once.
#pragma once

#include <map>
#include <memory>
#include <string>

#include "runtime/core/kernel.h"
#include "runtime/gl/egl_context.h"
#include "runtime/gl/gl_objects.h"
#include "runtime/gl/gl_program.h"

namespace sphstream::runtime::gl {

struct LineIntegralTextures {
  Texture full;     // 1D R32F, LineIntegralTable::full_samples
  Texture partial;  // 2D R32F, [rows = b][cols = u]
};

class RenderContext {
 public:
  explicit RenderContext(EglContext& egl);
  ~RenderContext();
  RenderContext(const RenderContext&) = delete;
  RenderContext& operator=(const RenderContext&) = delete;

  EglContext& egl() { return egl_; }
  ProgramCache& programs() { return programs_; }
  GpuMemoryTally& tally() { return tally_; }
  GLuint empty_vao() const { return vao_; }
  bool atomic_float() const { return atomic_float_; }  // GL_NV_shader_atomic_float
  GLint max_ssbo_block() const { return max_ssbo_block_; }
  const LineIntegralTextures& line_integral(KernelType kernel);
  // A scratch buffer kept from frame to frame under `role`, at least `bytes` long (grown when a
  // frame needs more; contents undefined): allocating the adaptive grid's lattices and ray
  // states anew cost ~45 ms a frame on llvmpipe, a tenth of a fluid close-up's iso frame.
  const Buffer& scratch(const std::string& role, std::size_t bytes);

 private:
  EglContext& egl_;
  ProgramCache programs_;
  GpuMemoryTally tally_;
  GLuint vao_ = 0;
  bool atomic_float_ = false;
  GLint max_ssbo_block_ = 0;
  std::map<KernelType, LineIntegralTextures> tables_;
  std::map<std::string, Buffer> scratch_;  // after tally_: released before it
};

// Float texture helpers (linear filtering, clamp to edge).
Texture make_texture_1d(GLenum internal, int width, GLenum format, const float* data,
                        GpuMemoryTally* tally, int bytes_per_texel);
Texture make_texture_2d(GLenum internal, int width, int height, GLenum format, const float* data,
                        GpuMemoryTally* tally, int bytes_per_texel);

}  // namespace sphstream::runtime::gl
