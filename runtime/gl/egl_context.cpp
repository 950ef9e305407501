// Headless EGL display/context creation and GL debug-output plumbing (see egl_context.h).
#include "runtime/gl/egl_context.h"

#include <epoxy/egl.h>
#include <epoxy/gl.h>

#include <cstring>
#include <mutex>
#include <stdexcept>
#include <vector>

namespace sphstream::runtime::gl {

struct EglContext::Impl {
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLContext context = EGL_NO_CONTEXT;
  std::mutex mutex;
  std::string first_error;  // first GL error reported by the debug callback since check()
  std::vector<std::string> extensions;
};

namespace {

bool has_token(const char* list, const char* token) {
  if (!list) return false;
  const std::size_t n = std::strlen(token);
  for (const char* p = list; (p = std::strstr(p, token)); p += n)
    if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0')) return true;
  return false;
}

// A device display, hardware first; EGL_NO_DISPLAY if the platform is unavailable.
EGLDisplay device_display() {
  const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (!has_token(client, "EGL_EXT_platform_device") ||
      !has_token(client, "EGL_EXT_device_enumeration"))
    return EGL_NO_DISPLAY;
  EGLint count = 0;
  if (!eglQueryDevicesEXT(0, nullptr, &count) || count <= 0) return EGL_NO_DISPLAY;
  std::vector<EGLDeviceEXT> devices(count);
  eglQueryDevicesEXT(count, devices.data(), &count);
  std::vector<EGLDeviceEXT> ordered;
  for (int pass = 0; pass < 2; ++pass)
    for (EGLDeviceEXT d : devices) {
      const bool software =
          has_token(eglQueryDeviceStringEXT(d, EGL_EXTENSIONS), "EGL_MESA_device_software");
      if (software == (pass == 1)) ordered.push_back(d);
    }
  for (EGLDeviceEXT d : ordered) {
    EGLDisplay dpy = eglGetPlatformDisplayEXT(EGL_PLATFORM_DEVICE_EXT, d, nullptr);
    EGLint major = 0, minor = 0;
    if (dpy != EGL_NO_DISPLAY && eglInitialize(dpy, &major, &minor)) return dpy;
  }
  return EGL_NO_DISPLAY;
}

EGLDisplay surfaceless_display() {
  const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (!has_token(client, "EGL_MESA_platform_surfaceless")) return EGL_NO_DISPLAY;
  EGLDisplay dpy =
      eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
  EGLint major = 0, minor = 0;
  if (dpy != EGL_NO_DISPLAY && eglInitialize(dpy, &major, &minor)) return dpy;
  return EGL_NO_DISPLAY;
}

void APIENTRY debug_callback(GLenum /*source*/, GLenum type, GLuint /*id*/, GLenum severity,
                             GLsizei length, const GLchar* message, const void* user) {
  if (type != GL_DEBUG_TYPE_ERROR && severity != GL_DEBUG_SEVERITY_HIGH) return;
  auto* impl = static_cast<EglContext::Impl*>(const_cast<void*>(user));
  std::lock_guard lock(impl->mutex);
  if (impl->first_error.empty()) impl->first_error.assign(message, length > 0 ? length : 0);
}

}  // namespace

EglContext::EglContext(const EglContextOptions& options) : impl_(std::make_unique<Impl>()) {
  EGLDisplay dpy = device_display();
  if (dpy == EGL_NO_DISPLAY) dpy = surfaceless_display();
  if (dpy == EGL_NO_DISPLAY)
    throw std::runtime_error(
        "EGL: no usable display (need EGL_EXT_platform_device or "
        "EGL_MESA_platform_surfaceless)");
  impl_->display = dpy;
  if (!eglBindAPI(EGL_OPENGL_API)) throw std::runtime_error("EGL: cannot bind the OpenGL API");

  const char* exts = eglQueryString(dpy, EGL_EXTENSIONS);
  EGLConfig config = EGL_NO_CONFIG_KHR;
  if (!has_token(exts, "EGL_KHR_no_config_context")) {
    const EGLint attribs[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE,
                              EGL_OPENGL_BIT, EGL_NONE};
    EGLint n = 0;
    if (!eglChooseConfig(dpy, attribs, &config, 1, &n) || n < 1)
      throw std::runtime_error("EGL: no OpenGL-capable config");
  }
  const EGLint ctx_attribs[] = {EGL_CONTEXT_MAJOR_VERSION,
                                4,
                                EGL_CONTEXT_MINOR_VERSION,
                                5,
                                EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                EGL_CONTEXT_OPENGL_DEBUG,
                                options.debug ? EGL_TRUE : EGL_FALSE,
                                EGL_NONE};
  impl_->context = eglCreateContext(dpy, config, EGL_NO_CONTEXT, ctx_attribs);
  if (impl_->context == EGL_NO_CONTEXT) {
    eglTerminate(dpy);
    throw std::runtime_error("EGL: cannot create an OpenGL 4.5 core context");
  }
  make_current();

  GLint n = 0;
  glGetIntegerv(GL_NUM_EXTENSIONS, &n);
  for (GLint i = 0; i < n; ++i)
    impl_->extensions.emplace_back(reinterpret_cast<const char*>(glGetStringi(GL_EXTENSIONS, i)));
  device_ = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  if (options.debug) {
    glEnable(GL_DEBUG_OUTPUT);
    glEnable(GL_DEBUG_OUTPUT_SYNCHRONOUS);
    glDebugMessageCallback(debug_callback, impl_.get());
  }
}

EglContext::~EglContext() {
  if (impl_->display == EGL_NO_DISPLAY) return;
  eglMakeCurrent(impl_->display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  if (impl_->context != EGL_NO_CONTEXT) eglDestroyContext(impl_->display, impl_->context);
  eglTerminate(impl_->display);
}

void EglContext::make_current() {
  if (!eglMakeCurrent(impl_->display, EGL_NO_SURFACE, EGL_NO_SURFACE, impl_->context))
    throw std::runtime_error("EGL: eglMakeCurrent without a surface failed");
}

bool EglContext::has_extension(const std::string& name) const {
  for (const auto& e : impl_->extensions)
    if (e == name) return true;
  return false;
}

void EglContext::check(const char* where) {
  std::string message;
  {
    std::lock_guard lock(impl_->mutex);
    message.swap(impl_->first_error);
  }
  const GLenum err = glGetError();
  if (message.empty() && err != GL_NO_ERROR) message = "glGetError() = " + std::to_string(err);
  if (!message.empty())
    throw std::runtime_error(std::string("GL error in ") + where + ": " + message);
}

}  // namespace sphstream::runtime::gl
