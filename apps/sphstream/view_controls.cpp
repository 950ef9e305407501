#include "apps/sphstream/view_controls.h"

#ifdef SPHSTREAM_HAVE_GLFW

#include <cctype>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "formats/input_error.h"

namespace sphstream::app::view {
namespace {
constexpr int kRangeDrag = -2;  // Input::button while Ctrl + left drag moves the tf range
}  // namespace

void moved(Input& in) {
  in.changed = true;
  in.last_motion = Clock::now();
}

void orbit(Input& in, double dx, double dy) {
  in.camera.yaw -= 3.0 * dx;
  in.camera.pitch = std::clamp(in.camera.pitch + 3.0 * dy, -1.55, 1.55);
  moved(in);
}

void dolly(Input& in, double dy) {
  in.camera.distance *= std::exp(2.0 * dy);
  moved(in);
}

void tf_range(Input& in, double dx, double dy) {
  runtime::RenderSettings& s = in.settings;
  double lo = std::isfinite(s.range_min) ? s.range_min : in.shown_range_min;
  double hi = std::isfinite(s.range_max) ? s.range_max : in.shown_range_max;
  if (!(hi > lo)) return;  // no frame shown yet
  // Column density is always shown on a log scale (runtime::to_rgb8).
  const bool log = (s.log_scale || s.mode == runtime::RenderMode::Column) && lo > 0.0;
  if (log) lo = std::log(lo), hi = std::log(hi);
  const double centre = 0.5 * (lo + hi) + dx * (hi - lo),
               half = 0.5 * (hi - lo) * std::exp(2.0 * dy);
  lo = centre - half, hi = centre + half;
  s.range_min = log ? std::exp(lo) : lo;
  s.range_max = log ? std::exp(hi) : hi;
  moved(in);
}

void pan(Input& in, double dx, double dy) {
  OrbitCamera& c = in.camera;
  const glm::dvec3 up = glm::cross(c.right(), c.forward());
  c.target += c.distance * (-dx * c.right() + dy * up);
  moved(in);
}

void press_key(Input& in, int key, GLFWwindow* w) {
  OrbitCamera& c = in.camera;
  const double step = 0.05 * c.distance;
  auto move = [&](const glm::dvec3& d) { c.target += d; };
  switch (key) {
    case GLFW_KEY_ESCAPE:
      glfwSetWindowShouldClose(w, 1);
      return;
    case GLFW_KEY_W:
      c.distance = std::max(c.distance - step, 1e-6 * in.home.distance);
      break;
    case GLFW_KEY_S:
      c.distance += step;
      break;
    case GLFW_KEY_A:
      move(-step * c.right());
      break;
    case GLFW_KEY_D:
      move(step * c.right());
      break;
    case GLFW_KEY_Q:
      move(-step * c.up);
      break;
    case GLFW_KEY_E:
      move(step * c.up);
      break;
    case GLFW_KEY_R:
      c = in.home;
      break;
    case GLFW_KEY_L:
      in.settings.log_scale = !in.settings.log_scale;
      break;
    case GLFW_KEY_EQUAL:
    case GLFW_KEY_KP_ADD:
      in.quality /= std::sqrt(2.0);
      break;
    case GLFW_KEY_MINUS:
    case GLFW_KEY_KP_SUBTRACT:
      in.quality *= std::sqrt(2.0);
      break;
    case GLFW_KEY_P:
      in.screenshot = true;
      return;
    case GLFW_KEY_H:
      in.hud = !in.hud;
      in.redraw = true;
      return;
    case GLFW_KEY_1:
    case GLFW_KEY_2:
    case GLFW_KEY_3:
    case GLFW_KEY_4: {
      const runtime::RenderMode modes[] = {runtime::RenderMode::Column, runtime::RenderMode::Dvr,
                                           runtime::RenderMode::Iso, runtime::RenderMode::Mixed};
      const runtime::RenderMode m = modes[key - GLFW_KEY_1];
      if ((m == runtime::RenderMode::Iso || m == runtime::RenderMode::Mixed) &&
          in.settings.iso_values.empty()) {
        in.message = "iso/mixed need --iso V1,V2...";
        return;
      }
      in.settings.mode = m;
      in.settings.field.weights = m != runtime::RenderMode::Column;  // as resolve_look
      if (in.auto_resample)  // as resolve_look chooses it per mode
        in.settings.resample_max_radius_cells =
            m == runtime::RenderMode::Iso || m == runtime::RenderMode::Mixed
                ? runtime::kIsoResampleMaxRadius
                : runtime::RenderSettings{}.resample_max_radius_cells;
      break;
    }
    default:
      return;
  }
  moved(in);
}

void on_key(GLFWwindow* w, int key, int, int action, int) {
  if (action == GLFW_RELEASE) return;
  press_key(*static_cast<Input*>(glfwGetWindowUserPointer(w)), key, w);
}

void on_button(GLFWwindow* w, int button, int action, int mods) {
  auto& in = *static_cast<Input*>(glfwGetWindowUserPointer(w));
  in.dragging = action == GLFW_PRESS;
  in.button = button;
  if (button == GLFW_MOUSE_BUTTON_LEFT && (mods & GLFW_MOD_SHIFT))
    in.button = GLFW_MOUSE_BUTTON_MIDDLE;
  if (button == GLFW_MOUSE_BUTTON_LEFT && (mods & GLFW_MOD_CONTROL)) in.button = kRangeDrag;
  glfwGetCursorPos(w, &in.last_x, &in.last_y);
}

void on_cursor(GLFWwindow* w, double x, double y) {
  auto& in = *static_cast<Input*>(glfwGetWindowUserPointer(w));
  if (!in.dragging) return;
  int width, height;
  glfwGetWindowSize(w, &width, &height);
  const double dx = (x - in.last_x) / std::max(width, 1),
               dy = (y - in.last_y) / std::max(height, 1);
  in.last_x = x, in.last_y = y;
  if (in.button == kRangeDrag)
    tf_range(in, dx, dy);
  else if (in.button == GLFW_MOUSE_BUTTON_LEFT)
    orbit(in, dx, dy);
  else if (in.button == GLFW_MOUSE_BUTTON_RIGHT)
    dolly(in, dy);
  else
    pan(in, dx, dy);
}

void on_scroll(GLFWwindow* w, double, double dy) {
  auto& in = *static_cast<Input*>(glfwGetWindowUserPointer(w));
  dolly(in, -0.05 * dy);
}

std::vector<ScriptStep> load_script(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw formats::InputError(path, "", -1, "cannot open");
  std::vector<ScriptStep> steps;
  std::string line;
  for (int n = 0; std::getline(in, line); ++n) {
    std::istringstream ls(line);
    ScriptStep s;
    if (!(ls >> s.verb) || s.verb[0] == '#') continue;
    bool ok = true;
    if (s.verb == "orbit" || s.verb == "pan" || s.verb == "range")
      ok = bool(ls >> s.a >> s.b);
    else if (s.verb == "dolly")
      ok = bool(ls >> s.a);
    else if (s.verb == "key" || s.verb == "grab" || s.verb == "hud")
      ok = bool(ls >> s.arg);
    else if (s.verb != "wait")
      ok = false;
    if (!ok) throw formats::InputError(path, "line", n + 1, "cannot read `" + line + "`");
    steps.push_back(s);
  }
  return steps;
}

void write_lines(const std::string& path, const std::vector<std::string>& lines) {
  std::ofstream out(path);
  for (const std::string& l : lines) out << l << '\n';
  if (!out) throw std::runtime_error(path + ": cannot write the HUD's text");
}

int glfw_key(const std::string& k) {
  const char c = k.size() == 1 ? char(std::toupper(static_cast<unsigned char>(k[0]))) : 0;
  if (c >= '1' && c <= '4') return GLFW_KEY_1 + (c - '1');
  if (c >= 'A' && c <= 'Z') return GLFW_KEY_A + (c - 'A');
  if (c == '+') return GLFW_KEY_EQUAL;
  if (c == '-') return GLFW_KEY_MINUS;
  throw std::invalid_argument("view --script: unknown key `" + k + "`");
}
}  // namespace sphstream::app::view

#endif
