// The controls of `sphstream view`: an orbit camera, what drags, the wheel and keys do to it
// (one function per gesture, shared by the GLFW callbacks and --script), and the script reader.
#pragma once

#ifdef SPHSTREAM_HAVE_GLFW

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "apps/sphstream/render_options.h"
#include "runtime/core/render_settings.h"

namespace sphstream::app::view {

// The orbit camera: look-at, distance, yaw and pitch about the world up axis.
struct OrbitCamera {
  glm::dvec3 target{0.0}, up{0.0, 1.0, 0.0};
  double distance = 10.0, yaw = 0.0, pitch = 0.0;

  void set(const glm::dvec3& eye, const glm::dvec3& look, const glm::dvec3& world_up) {
    target = look;
    up = glm::normalize(world_up);
    const glm::dvec3 d = eye - look;
    distance = std::max(glm::length(d), 1e-300);
    const glm::dvec3 ref = std::abs(up.y) < 0.9 ? glm::dvec3(0, 1, 0) : glm::dvec3(1, 0, 0);
    basis(ref);
    pitch = std::asin(std::clamp(glm::dot(d / distance, up), -1.0, 1.0));
    yaw = std::atan2(glm::dot(d, e1_), glm::dot(d, e0_));
  }
  glm::dvec3 eye() const {
    return target + distance * (std::cos(pitch) * (std::cos(yaw) * e0_ + std::sin(yaw) * e1_) +
                                std::sin(pitch) * up);
  }
  glm::dvec3 forward() const { return glm::normalize(target - eye()); }
  glm::dvec3 right() const { return glm::normalize(glm::cross(forward(), up)); }

 private:
  void basis(const glm::dvec3& ref) {
    e1_ = glm::normalize(glm::cross(up, ref));
    e0_ = glm::cross(e1_, up);
  }
  glm::dvec3 e0_{0, 0, 1}, e1_{1, 0, 0};
};

struct Input {
  OrbitCamera camera, home;
  double quality = 1.0;
  runtime::RenderSettings settings;
  bool changed = true, dragging = false;
  int button = -1;
  double last_x = 0, last_y = 0;
  Clock::time_point last_motion = Clock::now();
  bool screenshot = false;
  bool hud = false, redraw = false;  // H shows/hides the HUD; redraw: the frame shown again
  double shown_range_min = 0.0, shown_range_max = 0.0;  // the last frame's resolved tf range
  bool auto_resample = true;  // no --resample-max-radius: the 3D LOD follows the mode
  std::string message;
};

void moved(Input& in);

// Drags, as fractions of the window: what mouse buttons (and --script) do to the camera.
void orbit(Input& in, double dx, double dy);
void dolly(Input& in, double dy);
void pan(Input& in, double dx, double dy);
// The transfer function's range (Ctrl + left drag, script `range DX DY`): dx moves the window
// by that fraction of its width (right: up), dy widens it by e^{2 dy} about its centre (down:
// wider); in the logarithm of the values on a log scale. Starts from the last frame's resolved
// range when the range is automatic.
void tf_range(Input& in, double dx, double dy);

// A key press (GLFW key code); Esc asks `w` to close.
void press_key(Input& in, int key, GLFWwindow* w);

void on_key(GLFWwindow* w, int key, int, int action, int);

void on_button(GLFWwindow* w, int button, int action, int mods);

void on_cursor(GLFWwindow* w, double x, double y);

void on_scroll(GLFWwindow* w, double, double dy);

// --script: one step per line, run in order as if typed or dragged:
//   orbit DX DY | dolly DY | pan DX DY   (drags, fractions of the window)
//   range DX DY                          (a Ctrl + left drag: the transfer function's range)
//   key C                                (a key: one of 1234wasdqerlh+-)
//   wait                                 (until the exact frame of the current camera is shown)
//   grab FILE.npy                        (what the window shows, as --grab)
//   hud FILE.txt                         (the heads-up display's lines, shown or not)
// The window closes after the last step.
struct ScriptStep {
  std::string verb, arg;
  double a = 0, b = 0;
};

std::vector<ScriptStep> load_script(const std::string& path);
// `hud FILE`: the lines, one per line of FILE.
void write_lines(const std::string& path, const std::vector<std::string>& lines);

int glfw_key(const std::string& k);

}  // namespace sphstream::app::view

#endif
