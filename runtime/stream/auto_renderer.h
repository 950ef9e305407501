// AutoRenderer: `--backend auto`, the default. Per frame it takes the cpu renderer unless EGL
// offers a hardware GPU: on a software rasteriser (llvmpipe, softpipe, swrast), or with no EGL
// context at all, the native CPU renderer is the fast path (runtime/cpu); on a GPU the GL
// renderer. The volume modes on --grid full, which the cpu renderer does not draw, take GL on
// any EGL device, else the exact CPU reference.
// EGL is probed once, at the first frame, on the rendering thread (a GL context belongs to the
// thread that makes it current), and the context is kept for the GL frames. Every frame's stats
// name the backend taken and why (RenderStats::backend_reason).
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "runtime/core/renderer.h"

namespace sphstream::runtime {

class AutoRenderer : public Renderer {
 public:
  // gpu_cache_bytes: the GL renderer's GPU node cache (GlRenderer::set_gpu_cache), when taken.
  explicit AutoRenderer(std::uint64_t gpu_cache_bytes = 0);
  ~AutoRenderer() override;
  RenderResult render(const Frame& frame) override;
  // Column frames go to GL or cpu, which both read WorldParticles.
  bool reads_world(const RenderSettings& s) const override { return s.mode == RenderMode::Column; }
  // When the frames of these settings go to GL and it keeps nodes (probes EGL first).
  bool keeps_nodes(const RenderSettings& s) const override;

  // Whether a GL_RENDERER string names a software rasteriser rather than a GPU.
  static bool is_software(const std::string& device);

 private:
  void probe() const;
  Renderer* choose(const RenderSettings& s, std::string* reason) const;
  std::uint64_t gpu_cache_bytes_;
  // Probed at the first frame, or when keeps_nodes is first asked (on the rendering thread).
  mutable bool probed_ = false;
  mutable std::string gl_device_, gl_error_;  // the EGL device, or why no context could be made
  mutable std::unique_ptr<Renderer> gl_, cpu_, reference_;
};

}  // namespace sphstream::runtime
