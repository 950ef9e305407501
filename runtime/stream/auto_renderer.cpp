// AutoRenderer: the backend per frame (auto_renderer.h).
#include "runtime/stream/auto_renderer.h"

#include <algorithm>
#include <cctype>
#include <exception>

#include "runtime/cpu/cpu_renderer.h"
#include "runtime/gl/gl_renderer.h"
#include "runtime/reference/reference_renderer.h"
#include "runtime/stream/look.h"

namespace sphstream::runtime {

AutoRenderer::AutoRenderer(std::uint64_t gpu_cache_bytes) : gpu_cache_bytes_(gpu_cache_bytes) {}
AutoRenderer::~AutoRenderer() = default;

bool AutoRenderer::is_software(const std::string& device) {
  std::string d = device;
  std::transform(d.begin(), d.end(), d.begin(), [](unsigned char c) { return std::tolower(c); });
  for (const char* name : {"llvmpipe", "softpipe", "swrast", "software", "swiftshader"})
    if (d.find(name) != std::string::npos) return true;
  return false;
}

void AutoRenderer::probe() const {
  probed_ = true;
  try {
    auto gl = std::make_unique<gl::GlRenderer>();
    gl->set_gpu_cache(gpu_cache_bytes_ == kGpuCacheAuto ? gl->auto_gpu_cache_bytes()
                                                        : gpu_cache_bytes_);
    gl_device_ = gl->device();
    gl_ = std::move(gl);
  } catch (const std::exception& e) {
    gl_error_ = e.what();
  }
}

Renderer* AutoRenderer::choose(const RenderSettings& s, std::string* reason) const {
  if (!probed_) probe();
  // The cpu backend draws every mode except the volume modes on the full grid.
  const bool cpu_draws = s.mode == RenderMode::Column || s.grid == GridKind::Adaptive;
  if (gl_ && (!is_software(gl_device_) || !cpu_draws)) {
    *reason = is_software(gl_device_)
                  ? "--grid full, which the cpu backend does not draw; GL on '" + gl_device_ + "'"
                  : "EGL offers the GPU '" + gl_device_ + "'";
    return gl_.get();
  }
  if (cpu_draws) {
    if (!cpu_) cpu_ = std::make_unique<cpu::CpuRenderer>();
    *reason = gl_ ? "EGL offers only the software rasteriser '" + gl_device_ +
                        "': the native CPU renderer is faster"
                  : "no EGL context (" + gl_error_ + ")";
    return cpu_.get();
  }
  if (!reference_) reference_ = std::make_unique<ReferenceRenderer>();
  *reason = "no EGL context (" + gl_error_ +
            ") and --grid full, which the cpu backend does not draw: the exact CPU reference";
  return reference_.get();
}

bool AutoRenderer::keeps_nodes(const RenderSettings& s) const {
  std::string reason;
  return choose(s, &reason)->keeps_nodes(s);
}

RenderResult AutoRenderer::render(const Frame& frame) {
  std::string reason;
  Renderer* chosen = choose(frame.settings, &reason);
  RenderResult result = chosen->render(frame);
  result.stats.backend_reason = reason;
  return result;
}

}  // namespace sphstream::runtime
