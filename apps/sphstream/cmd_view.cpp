// `sphstream view`: an interactive window over a snapshot or a LOD store (GLFW).
//
// A render thread owns the renderer (its own headless EGL context) and the FrameSource; the
// window thread handles input and shows the newest finished frame, so the window stays
// responsive while a frame takes seconds on a software rasteriser. While the camera moves, frames
// are previews: a quarter of the resolution and, from a store, served from resident nodes and
// stand-ins without waiting (runtime/pager). Once the camera rests, the full-resolution exact
// frame follows. What is shown is exactly what `render -o` writes (runtime::to_rgb8).
//
// Controls: left drag orbit · right drag / wheel dolly · middle drag (or shift + left) pan ·
// W/S forward/back · A/D left/right · Q/E down/up · 1-4 column/dvr/iso/mixed · +/- quality λ ·
// L log scale · R reset camera · P screenshot (view-NNN.png) · Esc quit.
#include "apps/sphstream/commands.h"

#ifdef SPHSTREAM_HAVE_GLFW

#include <epoxy/gl.h>
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include <atomic>
#include <cctype>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "apps/sphstream/frame.h"
#include "apps/sphstream/frame_source.h"
#include "apps/sphstream/render_options.h"
#include "formats/input_error.h"
#include "runtime/core/image.h"

namespace sphstream::app {
namespace {

struct ViewCommand {
  RenderOptions look;
  std::vector<double> eye, look_at;
  std::string cache, resident = "64M", grab, script;
  int frames = 0;  // > 0: quit after this many exact frames (scripts, tests)
};

// What the window asks the render thread for.
struct Request {
  runtime::Camera camera;
  runtime::RenderSettings settings;
  double quality = 1.0;
  bool preview = false;
  std::uint64_t id = 0;
};

struct Shown {
  int width = 0, height = 0;
  std::vector<unsigned char> rgb;
  bool preview = false;
  std::uint64_t id = 0;
  std::string caption;
};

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

class RenderThread {
 public:
  RenderThread(const ViewCommand& c, SourceOptions so) : command_(c), so_(std::move(so)) {
    thread_ = std::thread([this] { run(); });
  }
  ~RenderThread() {
    {
      std::lock_guard lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    thread_.join();
  }
  // Replaces any request not yet started.
  void post(const Request& r) {
    {
      std::lock_guard lock(mutex_);
      pending_ = r;
    }
    wake_.notify_all();
  }
  std::optional<Shown> take() {
    std::lock_guard lock(mutex_);
    std::optional<Shown> s = std::move(shown_);
    shown_.reset();
    return s;
  }
  // The first error of the render thread (rethrown by the window thread).
  std::exception_ptr error() {
    std::lock_guard lock(mutex_);
    return error_;
  }
  // Waits until the source is open; its data bounds.
  void bounds(glm::dvec3& lo, glm::dvec3& hi) {
    std::unique_lock lock(mutex_);
    wake_.wait(lock, [&] { return opened_ || error_; });
    if (error_) std::rethrow_exception(error_);
    lo = lo_, hi = hi_;
  }

 private:
  void run() {
    try {
      FrameSource source(command_.look.inputs, so_);
      auto renderer = make_renderer(command_.look);
      {
        std::lock_guard lock(mutex_);
        source.support_bounds(lo_, hi_);
        opened_ = true;
      }
      wake_.notify_all();
      while (true) {
        Request r;
        {
          std::unique_lock lock(mutex_);
          wake_.wait(lock, [&] { return stop_ || pending_; });
          if (stop_) return;
          r = *pending_;
          pending_.reset();
        }
        const auto t0 = Clock::now();
        RenderOptions o = command_.look;
        o.settings = r.settings;
        const runtime::ViewTransform view(r.camera);
        const SourceFrame particles = source.acquire(view, !r.preview);
        const FrameOutput out = render_frame(*renderer, view, particles, o, o.inputs.front());
        Shown s;
        s.width = out.result.image.width;
        s.height = out.result.image.height;
        s.rgb = runtime::to_rgb8(out.result.image);
        s.preview = r.preview;
        s.id = r.id;
        char caption[256];
        std::snprintf(caption, sizeof caption, "%s %dx%d%s, %.3g particles%s, %.2f s",
                      runtime::mode_name(r.settings.mode), s.width, s.height,
                      r.preview ? " preview" : "", double(particles.particles),
                      source.is_store() ? (" at quality " + fmt(particles.quality)).c_str() : "",
                      seconds_since(t0));
        s.caption = caption;
        std::lock_guard lock(mutex_);
        shown_ = std::move(s);
      }
    } catch (...) {
      std::lock_guard lock(mutex_);
      error_ = std::current_exception();
      wake_.notify_all();
    }
  }
  static std::string fmt(double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.3g", v);
    return b;
  }

  const ViewCommand& command_;
  SourceOptions so_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::optional<Request> pending_;
  std::optional<Shown> shown_;
  std::exception_ptr error_;
  bool stop_ = false, opened_ = false;
  glm::dvec3 lo_{0.0}, hi_{0.0};
  std::thread thread_;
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
    glUseProgram(program_);
    glBindVertexArray(vao_);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, texture_);
    glDrawArrays(GL_TRIANGLES, 0, 3);
  }

 private:
  GLuint program_ = 0, vao_ = 0, texture_ = 0;
  bool has_image_ = false;
};

// The window's back buffer as an (H, W, 3) image of 0-255 values, row 0 at the top.
runtime::Image grab_window(int width, int height) {
  std::vector<unsigned char> rgb(std::size_t(width) * height * 3);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadBuffer(GL_BACK);
  glReadPixels(0, 0, width, height, GL_RGB, GL_UNSIGNED_BYTE, rgb.data());
  runtime::Image out(width, height, 3);
  for (int row = 0; row < height; ++row)
    for (int col = 0; col < width; ++col)
      for (int k = 0; k < 3; ++k)
        out.at(col, row, k) = rgb[(std::size_t(height - 1 - row) * width + col) * 3 + k];
  return out;
}

struct Input {
  OrbitCamera camera, home;
  double quality = 1.0;
  runtime::RenderSettings settings;
  bool changed = true, dragging = false;
  int button = -1;
  double last_x = 0, last_y = 0;
  Clock::time_point last_motion = Clock::now();
  bool screenshot = false;
  bool auto_resample = true;  // no --resample-max-radius: the 3D LOD follows the mode
  std::string message;
};

void moved(Input& in) {
  in.changed = true;
  in.last_motion = Clock::now();
}

// Drags, as fractions of the window: what mouse buttons (and --script) do to the camera.
void orbit(Input& in, double dx, double dy) {
  in.camera.yaw -= 3.0 * dx;
  in.camera.pitch = std::clamp(in.camera.pitch + 3.0 * dy, -1.55, 1.55);
  moved(in);
}
void dolly(Input& in, double dy) {
  in.camera.distance *= std::exp(2.0 * dy);
  moved(in);
}
void pan(Input& in, double dx, double dy) {
  OrbitCamera& c = in.camera;
  const glm::dvec3 up = glm::cross(c.right(), c.forward());
  c.target += c.distance * (-dx * c.right() + dy * up);
  moved(in);
}

// A key press (GLFW key code); Esc asks `w` to close.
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
  in.button = (button == GLFW_MOUSE_BUTTON_LEFT && (mods & GLFW_MOD_SHIFT))
                  ? GLFW_MOUSE_BUTTON_MIDDLE
                  : button;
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
  if (in.button == GLFW_MOUSE_BUTTON_LEFT)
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

// --script: one step per line, run in order as if typed or dragged:
//   orbit DX DY | dolly DY | pan DX DY   (drags, fractions of the window)
//   key C                                (a key: one of 1234wasdqerl+-)
//   wait                                 (until the exact frame of the current camera is shown)
//   grab FILE.npy                        (what the window shows, as --grab)
// The window closes after the last step.
struct ScriptStep {
  std::string verb, arg;
  double a = 0, b = 0;
};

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
    if (s.verb == "orbit" || s.verb == "pan")
      ok = bool(ls >> s.a >> s.b);
    else if (s.verb == "dolly")
      ok = bool(ls >> s.a);
    else if (s.verb == "key" || s.verb == "grab")
      ok = bool(ls >> s.arg);
    else if (s.verb != "wait")
      ok = false;
    if (!ok) throw formats::InputError(path, "line", n + 1, "cannot read `" + line + "`");
    steps.push_back(s);
  }
  return steps;
}

int glfw_key(const std::string& k) {
  const char c = k.size() == 1 ? char(std::toupper(static_cast<unsigned char>(k[0]))) : 0;
  if (c >= '1' && c <= '4') return GLFW_KEY_1 + (c - '1');
  if (c >= 'A' && c <= 'Z') return GLFW_KEY_A + (c - 'A');
  if (c == '+') return GLFW_KEY_EQUAL;
  if (c == '-') return GLFW_KEY_MINUS;
  throw std::invalid_argument("view --script: unknown key `" + k + "`");
}

void run_view(ViewCommand& c) {
  RenderOptions& o = c.look;
  resolve_look(o);
  if (!glfwInit())
    throw std::runtime_error(
        "view: cannot open a window (no display? run under X, or `xvfb-run sphstream view ...`)");
  struct Terminate {
    ~Terminate() { glfwTerminate(); }
  } terminate;
  SourceOptions so = source_options(o);
  so.cache_bytes = c.cache.empty() ? physical_memory() / 4 : size_option(c.cache);
  so.resident_bytes = size_option(c.resident);
  RenderThread worker(c, so);
  glm::dvec3 lo, hi;
  worker.bounds(lo, hi);

  Input in;
  in.settings = o.settings;
  in.quality = o.quality;
  in.auto_resample = std::isnan(o.resample_max_radius);
  const glm::dvec3 centre = c.look_at.empty() ? 0.5 * (lo + hi) : to_vec3(c.look_at);
  const double fit = 0.5 * glm::length(hi - lo) / std::sin(0.5 * o.fov * M_PI / 180.0);
  const glm::dvec3 eye = c.eye.empty() ? centre + glm::dvec3(0, 0, fit) : to_vec3(c.eye);
  in.camera.set(eye, centre, to_vec3(o.up));
  in.home = in.camera;

  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_RESIZABLE, GLFW_FALSE);
  GLFWwindow* window = glfwCreateWindow(o.width, o.height, "sphstream view", nullptr, nullptr);
  if (!window) throw std::runtime_error("view: cannot create an OpenGL 3.3 window");
  glfwMakeContextCurrent(window);
  glfwSwapInterval(1);
  glfwSetWindowUserPointer(window, &in);
  glfwSetKeyCallback(window, on_key);
  glfwSetMouseButtonCallback(window, on_button);
  glfwSetCursorPosCallback(window, on_cursor);
  glfwSetScrollCallback(window, on_scroll);
  {
    Blitter blit;
    std::uint64_t next_id = 1, exact_posted = 0;
    int exact_frames = 0, screenshots = 0;
    std::string caption;
    auto request = [&](bool preview) {
      Request r;
      r.camera.eye = in.camera.eye();
      r.camera.look_at = in.camera.target;
      r.camera.up = in.camera.up;
      r.camera.fov_y_deg = o.fov;
      const int div = preview ? 4 : 1;
      r.camera.width = std::max(1, o.width / div);
      r.camera.height = std::max(1, o.height / div);
      r.settings = in.settings;
      r.quality = in.quality;
      r.preview = preview;
      r.id = next_id++;
      if (!preview) exact_posted = r.id;
      worker.post(r);
    };
    request(false);  // the first frame is exact: nothing moved yet
    in.changed = false;
    const std::vector<ScriptStep> script =
        c.script.empty() ? std::vector<ScriptStep>{} : load_script(c.script);
    std::size_t step = 0;
    std::uint64_t shown_exact = 0;  // id of the last exact frame shown
    runtime::Image last_grab;
    bool waiting = false;
    while (!glfwWindowShouldClose(window)) {
      glfwWaitEventsTimeout(0.05);
      if (auto e = worker.error()) std::rethrow_exception(e);
      // Script steps up to the next `wait`, which holds until the current camera's exact frame.
      if (!script.empty()) {
        if (waiting && !in.changed && shown_exact == exact_posted && exact_posted == next_id - 1)
          waiting = false;
        while (!waiting && step < script.size()) {
          const ScriptStep& st = script[step++];
          if (st.verb == "orbit")
            orbit(in, st.a, st.b);
          else if (st.verb == "dolly")
            dolly(in, st.a);
          else if (st.verb == "pan")
            pan(in, st.a, st.b);
          else if (st.verb == "key")
            press_key(in, glfw_key(st.arg), window);
          else if (st.verb == "grab")
            runtime::write_npy(st.arg, last_grab);
          else
            waiting = true;
        }
        if (!waiting && step == script.size()) break;
      }
      const bool resting = seconds_since(in.last_motion) > 0.3;
      if (in.changed) {
        request(!resting);
        in.changed = false;
      } else if (resting && exact_posted < next_id - 1) {
        request(false);  // the camera came to rest after previews
      }
      if (auto s = worker.take()) {
        blit.upload(*s);
        caption = s->caption;
        int fw, fh;
        glfwGetFramebufferSize(window, &fw, &fh);
        blit.draw(fw, fh);
        if (!s->preview && s->id == exact_posted) {
          ++exact_frames;
          shown_exact = s->id;
          last_grab = grab_window(fw, fh);
          if (!c.grab.empty()) runtime::write_npy(c.grab, last_grab);
        }
        glfwSwapBuffers(window);
        glfwSetWindowTitle(
            window, ("sphstream view: " + caption + (in.message.empty() ? "" : " | " + in.message))
                        .c_str());
        if (c.frames > 0 && exact_frames >= c.frames) break;
      }
      if (in.screenshot) {
        in.screenshot = false;
        int fw, fh;
        glfwGetFramebufferSize(window, &fw, &fh);
        char name[32];
        std::snprintf(name, sizeof name, "view-%03d.png", screenshots++);
        blit.draw(fw, fh);
        const runtime::Image g = grab_window(fw, fh);
        runtime::Image rgba(fw, fh, 4);
        for (std::size_t p = 0; p < std::size_t(fw) * fh; ++p) {
          for (int k = 0; k < 3; ++k) rgba.pixels[p * 4 + k] = g.pixels[p * 3 + k] / 255.0f;
          rgba.pixels[p * 4 + 3] = 1.0f;
        }
        runtime::write_png(name, rgba);
        in.message = std::string("saved ") + name;
      }
    }
  }
  glfwDestroyWindow(window);
}

}  // namespace

void add_view_command(CLI::App& app) {
  auto c = std::make_shared<ViewCommand>();
  CLI::App* cmd = app.add_subcommand(
      "view",
      "Interactive window: left drag orbit, right drag/wheel dolly, middle drag pan, WASDQE "
      "move, 1-4 mode, +/- quality, L log, R reset, P screenshot, Esc quit");
  add_input_options(cmd, c->look);
  cmd->add_option("--eye", c->eye, "Initial camera position X,Y,Z (default: fitted to the data)")
      ->delimiter(',')
      ->expected(3);
  cmd->add_option("--look-at", c->look_at, "Orbit centre X,Y,Z (default: data centre)")
      ->delimiter(',')
      ->expected(3);
  cmd->add_option("--cache", c->cache,
                  "LOD store input: node cache, like 2G (default a quarter of the RAM)");
  cmd->add_option("--resident", c->resident,
                  "LOD store input: top tree levels kept loaded as stand-ins for previews")
      ->capture_default_str();
  cmd->add_option("--frames", c->frames,
                  "Quit after this many full-resolution frames (0: when the window closes)")
      ->capture_default_str();
  cmd->add_option("--script", c->script,
                  "Drive the window from a file: lines `orbit DX DY`, `dolly DY`, `pan DX DY`, "
                  "`key C`, `wait`, `grab FILE.npy`; it closes after the last");
  cmd->add_option("--grab", c->grab,
                  "Write what the window shows after each full-resolution frame as (H,W,3) "
                  "0-255 .npy");
  add_look_options(cmd, c->look);
  cmd->callback([c] { run_view(*c); });
}

}  // namespace sphstream::app

#else  // built without GLFW

#include <stdexcept>

namespace sphstream::app {

void add_view_command(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand("view", "Interactive window (this build has no GLFW)");
  cmd->allow_extras();
  cmd->callback([] {
    throw std::runtime_error(
        "view: this sphstream was built without GLFW (apt-get install libglfw3-dev, rebuild)");
  });
}

}  // namespace sphstream::app

#endif
