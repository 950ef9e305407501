// EglContext: a headless OpenGL 4.5 core context over EGL (no window, no X/Wayland), owned RAII.
//
// Display selection: EGL_EXT_platform_device, preferring a hardware device (NVIDIA's EGL device
// platform) over a software one (Mesa llvmpipe); EGL_MESA_platform_surfaceless as a fallback. The
// context is made current on the constructing thread without a surface (EGL_KHR_surfaceless_
// context); all rendering goes to framebuffer objects and buffers.
//
// Errors: in debug builds (NDEBUG undefined) or when `debug` is requested, a GL debug-output
// callback records GL errors; check() throws std::runtime_error with the first recorded message
// (the callback itself never throws through the driver). check() also polls glGetError.
#pragma once

#include <memory>
#include <string>

namespace sphstream::runtime::gl {

struct EglContextOptions {
#ifdef NDEBUG
  bool debug = false;
#else
  bool debug = true;
#endif
};

class EglContext {
 public:
  explicit EglContext(const EglContextOptions& options = {});
  ~EglContext();
  EglContext(const EglContext&) = delete;
  EglContext& operator=(const EglContext&) = delete;

  void make_current();
  const std::string& device() const { return device_; }  // GL_RENDERER
  bool has_extension(const std::string& name) const;
  // Throws std::runtime_error("GL error in <where>: ...") if an error was recorded.
  void check(const char* where);

  struct Impl;  // EGL handles and the debug callback's error slot (egl_context.cpp)

 private:
  std::unique_ptr<Impl> impl_;
  std::string device_;
};

}  // namespace sphstream::runtime::gl
