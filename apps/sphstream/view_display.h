// What `sphstream view` shows: a finished frame as 8-bit RGB (runtime::to_rgb8), drawn over
// the whole window, and the window's contents read back (--grab, screenshots, tests).
#pragma once

#ifdef SPHSTREAM_HAVE_GLFW

#include <epoxy/gl.h>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "runtime/core/image.h"

namespace sphstream::app::view {

struct Shown {
  int width = 0, height = 0;
  std::vector<unsigned char> rgb;
  bool preview = false;
  std::uint64_t id = 0;
  std::string caption;
  std::vector<std::string> hud;             // the render thread's lines of the HUD (view_hud.h)
  double range_min = 0.0, range_max = 0.0;  // the transfer function's range, resolved
};

// Draws an RGB8 image over the whole window (nearest or linear magnification).
class Blitter {
 public:
  Blitter() {
    const char* vs = R"(#version 330 core
      out vec2 uv;
      void main() {
        vec2 p = vec2((gl_VertexID << 1) & 2, gl_VertexID & 2);  // one triangle over the screen
        uv = vec2(p.x, 1.0 - p.y);  // texture row 0 is the image's top row
        gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
      })";
    const char* fs = R"(#version 330 core
      in vec2 uv; out vec4 colour; uniform sampler2D image;
      void main() { colour = vec4(texture(image, uv).rgb, 1.0); })";
    program_ = glCreateProgram();
    for (auto [type, src] : {std::pair{GL_VERTEX_SHADER, vs}, std::pair{GL_FRAGMENT_SHADER, fs}}) {
      const GLuint s = glCreateShader(type);
      glShaderSource(s, 1, &src, nullptr);
      glCompileShader(s);
      GLint ok = 0;
      glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
      if (!ok) throw std::runtime_error("view: display shader failed to compile");
      glAttachShader(program_, s);
      glDeleteShader(s);
    }
    glLinkProgram(program_);
    glGenVertexArrays(1, &vao_);
    glGenTextures(1, &texture_);
  }
  ~Blitter() {
    glDeleteTextures(1, &texture_);
    glDeleteVertexArrays(1, &vao_);
    glDeleteProgram(program_);
  }
  void upload(const Shown& s) {
    glBindTexture(GL_TEXTURE_2D, texture_);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGB8, s.width, s.height, 0, GL_RGB, GL_UNSIGNED_BYTE,
                 s.rgb.data());
    const GLint filter = s.preview ? GL_LINEAR : GL_NEAREST;
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, filter);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, filter);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    has_image_ = true;
  }
  void draw(int width, int height) {
    glViewport(0, 0, width, height);
    glClearColor(0, 0, 0, 1);
    glClear(GL_COLOR_BUFFER_BIT);
    if (!has_image_) return;
    draw_texture();
  }
  // The image at its own size in the window's top-left corner, over what is drawn (the HUD).
  void draw_corner(int window_height, int width, int height) {
    if (!has_image_) return;
    glViewport(0, window_height - height, width, height);
    draw_texture();
  }

 private:
  void draw_texture() {
    glUseProgram(program_);
    glBindVertexArray(vao_);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, texture_);
    glDrawArrays(GL_TRIANGLES, 0, 3);
  }
  GLuint program_ = 0, vao_ = 0, texture_ = 0;
  bool has_image_ = false;
};

// The window's back buffer as an (H, W, 3) image of 0-255 values, row 0 at the top.
runtime::Image grab_window(int width, int height);

}  // namespace sphstream::app::view

#endif
