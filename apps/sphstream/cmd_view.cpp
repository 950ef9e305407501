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
// ctrl + left drag the transfer function's range (sideways: move, up/down: narrow/widen) ·
// W/S forward/back · A/D left/right · Q/E down/up · 1-4 column/dvr/iso/mixed · +/- quality λ ·
// L log scale · R reset camera · P screenshot (view-NNN.png) · H heads-up display · Esc quit.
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

#include "apps/sphstream/frame_stats.h"
#include "apps/sphstream/option_checks.h"
#include "apps/sphstream/render_options.h"
#include "apps/sphstream/view_controls.h"
#include "apps/sphstream/view_display.h"
#include "apps/sphstream/view_hud.h"
#include "formats/input_error.h"
#include "preprocess/memory_budget.h"
#include "runtime/core/image.h"
#include "runtime/stream/frame_budget.h"

namespace sphstream::app {
namespace {

using namespace view;  // the window's controls and display (view_controls.h, view_display.h)

struct ViewCommand {
  RenderOptions look;
  std::vector<double> eye, look_at;
  std::string cache, resident = "64M", grab, script;
  int frames = 0;           // > 0: quit after this many exact frames (scripts, tests)
  double target_fps = 0.0;  // > 0: the moving camera's frames are fitted to this rate (stores)
  bool hud = false;
};

// What the window asks the render thread for.
struct Request {
  runtime::Camera camera;
  runtime::RenderSettings settings;
  double quality = 1.0;
  bool preview = false;
  std::uint64_t id = 0;
};

class RenderThread {
 public:
  RenderThread(const ViewCommand& c, runtime::SourceOptions so) : command_(c), so_(std::move(so)) {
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
      runtime::FrameSource source(command_.look.inputs, so_);
      auto renderer = make_renderer(command_.look);
      // --target-fps: the previews of a moving camera get the particle budget of a frame-time
      // model (frame_budget.h); a resting camera's frame is the cut at the quality asked.
      std::optional<runtime::FrameBudget> budget;
      if (command_.target_fps > 0.0)
        budget = frame_budget(source, command_.look, 1.0 / command_.target_fps, "--target-fps");
      int previews = 0;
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
        source.set_quality(r.quality);
        const bool budgeted = budget && r.preview;
        source.set_particle_budget(budgeted ? budget->next(false) : 0);
        const runtime::SourceFrame particles = source.acquire(
            view, r.preview ? runtime::Fidelity::Available : runtime::Fidelity::Exact);
        const runtime::FrameResult out = runtime::render_frame(
            *renderer, budgeted ? frame_request(o, view, *budget) : frame_request(o, view),
            particles);
        // The first preview warms up (shader compilation, first-touch) and is not modelled.
        if (budgeted && previews++ > 0) budget->observe(particles.particles, seconds_since(t0));
        Shown s;
        s.width = out.render.image.width;
        s.height = out.render.image.height;
        s.rgb = shown_rgb(out.render.image, o.settings);
        s.preview = r.preview;
        s.id = r.id;
        char caption[256];
        std::snprintf(caption, sizeof caption, "%s %dx%d%s, %.3g particles%s, %.2f s%s",
                      runtime::mode_name(r.settings.mode), s.width, s.height,
                      r.preview ? " preview" : "", double(particles.particles),
                      source.is_store() ? (" at quality " + fmt(particles.quality)).c_str() : "",
                      seconds_since(t0),
                      budgeted ? (" (target " + fmt(1e3 * budget->target()) + " ms)").c_str() : "");
        s.caption = caption;
        s.range_min = out.resolved.range_min;
        s.range_max = out.resolved.range_max;
        if (out.render.image.channels == 1) {  // column density: the range its colours span
          const auto shown = runtime::column_colour_range(out.render.image, o.settings.range_min,
                                                          o.settings.range_max);
          s.range_min = shown[0], s.range_max = shown[1];
        }
        s.hud = hud_lines(r, s, out, particles, source, seconds_since(t0),
                          budgeted ? budget->target() : 0.0);
        std::lock_guard lock(mutex_);
        shown_ = std::move(s);
      }
    } catch (...) {
      std::lock_guard lock(mutex_);
      error_ = std::current_exception();
      wake_.notify_all();
    }
  }
  // What the HUD shows of a frame (the window adds the frame rate).
  static std::vector<std::string> hud_lines(const Request& r, const Shown& s,
                                            const runtime::FrameResult& out,
                                            const runtime::SourceFrame& particles,
                                            const runtime::FrameSource& source, double seconds,
                                            double target) {
    char line[160];
    std::vector<std::string> lines;
    auto add = [&](auto... args) {
      std::snprintf(line, sizeof line, args...);
      lines.emplace_back(line);
    };
    add("%s %dx%d%s via %s", runtime::mode_name(r.settings.mode), s.width, s.height,
        r.preview ? " preview" : "", out.render.stats.backend.c_str());
    // The camera as `render --eye --look-at` takes it (the up vector is --up's).
    const glm::dvec3 &e = r.camera.eye, &a = r.camera.look_at;
    add("eye %.6g,%.6g,%.6g look-at %.6g,%.6g,%.6g", e.x, e.y, e.z, a.x, a.y, a.z);
    if (target > 0.0)
      add("frame %.0f ms (target %.0f ms)", 1e3 * seconds, 1e3 * target);
    else
      add("frame %.0f ms", 1e3 * seconds);
    add("particles %.3g drawn, %.3g in view", double(particles.particles),
        double(out.particles_in_view));
    if (source.is_store()) {
      add("LOD quality %.3g (asked %.3g)", particles.quality, r.quality);
      // The adaptive grid's cell, which a --target-fps preview may coarsen (frame_budget.h).
      if (r.settings.mode != runtime::RenderMode::Column &&
          r.settings.grid == runtime::GridKind::Adaptive)
        add("grid cell %.3g h (asked %.3g)", out.resolved.grid_cell_factor,
            r.settings.grid_cell_factor);
      // How far the cut moves the mass in view (lod_cut.h's CutDisplacement): the cut's own
      // error estimate, 0 px for the leaves.
      if (particles.lod) {
        const runtime::CutDisplacement& d = particles.lod->displacement;
        add("cut error: mass moved %.2g px RMS (max %.2g), %.0f%% coarse", d.rms(), d.max_delta,
            100.0 * d.coarse_fraction());
      }
      const auto p = source.pager_stats();
      const std::uint64_t loading = particles.lod ? particles.lod->missing : 0;
      add("nodes: %llu resident, %llu cached (%.0f MB), %llu loading",
          static_cast<unsigned long long>(p->resident_nodes),
          static_cast<unsigned long long>(p->cache_nodes), p->cache_bytes / 1e6,
          static_cast<unsigned long long>(loading));
    } else {
      add("snapshot: every particle");
    }
    add("memory: host %.0f MB, GPU %.0f MB", preprocess::current_rss_bytes() / 1e6,
        out.render.stats.gpu_bytes / 1e6);
    const auto& extra = out.render.stats.extra;
    // --gpu-cache: the nodes resident on the GPU, and what this frame uploaded.
    if (const auto c = extra.find("gpu_cache"); c != extra.end() && c->is_object())
      add("GPU cache: %llu nodes (%.0f MB), %.1f MB uploaded",
          static_cast<unsigned long long>((*c)["resident_nodes"].get<std::uint64_t>()),
          (*c)["resident_bytes"].get<double>() / 1e6, (*c)["uploaded_bytes"].get<double>() / 1e6);
    // The column frames' own estimate of their 2D level-of-detail error (column_lod_error.h);
    // the volume modes have none yet.
    if (const auto e = extra.find("lod_error_estimate"); e != extra.end() && e->is_number())
      add("2D LOD error %.2g rel. L2 (estimate)", e->get<double>());
    else
      add("2D LOD error: no estimate for %s", runtime::mode_name(r.settings.mode));
    return lines;
  }
  static std::string fmt(double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.3g", v);
    return b;
  }

  const ViewCommand& command_;
  runtime::SourceOptions so_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::optional<Request> pending_;
  std::optional<Shown> shown_;
  std::exception_ptr error_;
  bool stop_ = false, opened_ = false;
  glm::dvec3 lo_{0.0}, hi_{0.0};
  std::thread thread_;
};

void run_view(ViewCommand& c) {
  RenderOptions& o = c.look;
  resolve_look(o);
  if (!glfwInit())
    throw std::runtime_error(
        "view: cannot open a window (no display? run under X, or `xvfb-run sphstream view ...`)");
  struct Terminate {
    ~Terminate() { glfwTerminate(); }
  } terminate;
  runtime::SourceOptions so = source_options(o);
  so.density = true;  // the mode keys switch to the volume modes, which need it
  so.cache_bytes = c.cache.empty() ? physical_memory() / 4 : size_option("--cache", c.cache, true);
  so.resident_bytes = size_option("--resident", c.resident, true);
  RenderThread worker(c, so);
  glm::dvec3 lo, hi;
  worker.bounds(lo, hi);

  Input in;
  in.settings = o.settings;
  in.quality = o.quality;
  in.auto_resample = std::isnan(o.resample_max_radius);
  in.hud = c.hud;
  const glm::dvec3 centre = c.look_at.empty() ? 0.5 * (lo + hi) : to_vec3(c.look_at);
  const double fit = fit_distance(lo, hi, o.fov);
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
    Blitter blit, hud_blit;
    std::vector<std::string> hud_text;  // the last frame's HUD lines
    std::optional<Clock::time_point> shown_at;
    double fps = 0.0;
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
    std::vector<std::string> last_hud;  // the HUD's lines of the last exact frame shown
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
          else if (st.verb == "range")
            tf_range(in, st.a, st.b);
          else if (st.verb == "key")
            press_key(in, glfw_key(st.arg), window);
          else if (st.verb == "grab")
            runtime::write_npy(st.arg, last_grab);
          else if (st.verb == "hud")
            write_lines(st.arg, last_hud);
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
      std::optional<Shown> s = worker.take();
      if (s) {
        blit.upload(*s);
        caption = s->caption;
        hud_text = s->hud;
        in.shown_range_min = s->range_min;
        in.shown_range_max = s->range_max;
        const auto now = Clock::now();  // frames shown per second, smoothed over ~5 frames
        if (shown_at)
          fps = fps > 0.0 ? 0.8 * fps + 0.2 / seconds_since(*shown_at)
                          : 1.0 / seconds_since(*shown_at);
        shown_at = now;
      }
      if (s || in.redraw) {
        in.redraw = false;
        int fw, fh;
        glfwGetFramebufferSize(window, &fw, &fh);
        blit.draw(fw, fh);
        std::vector<std::string> lines = hud_text;
        char rate[64];
        if (fps > 0.0)
          std::snprintf(rate, sizeof rate, "%.1f frames/s shown", fps);
        else
          std::snprintf(rate, sizeof rate, "frames/s: - (one frame shown)");
        lines.insert(lines.begin(), rate);
        if (in.hud && !hud_text.empty()) {
          const Shown panel = hud_panel(lines, fw >= 640 ? 2 : 1);
          hud_blit.upload(panel);
          hud_blit.draw_corner(fh, panel.width, panel.height);
        }
        const bool exact = s ? !s->preview && s->id == exact_posted : shown_exact == exact_posted;
        if (exact) {
          if (s) ++exact_frames, shown_exact = s->id;
          last_grab = grab_window(fw, fh);
          last_hud = lines;
          if (!c.grab.empty()) runtime::write_npy(c.grab, last_grab);
        }
        glfwSwapBuffers(window);
        glfwSetWindowTitle(
            window, ("sphstream view: " + caption + (in.message.empty() ? "" : " | " + in.message))
                        .c_str());
        if (s && c.frames > 0 && exact_frames >= c.frames) break;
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
      "move, Ctrl+drag transfer-function range, 1-4 mode, +/- quality, L log, R reset, P "
      "screenshot, H HUD, Esc quit");
  add_input_options(cmd, c->look);
  cmd->add_option("--eye", c->eye, "Initial camera position X,Y,Z (default: fitted to the data)")
      ->delimiter(',')
      ->expected(3)
      ->check(finite());
  cmd->add_option("--look-at", c->look_at, "Orbit centre X,Y,Z (default: data centre)")
      ->delimiter(',')
      ->expected(3)
      ->check(finite());
  cmd->add_flag("--hud", c->hud, "Start with the heads-up display shown (key H toggles it)");
  cmd->add_option("--target-fps", c->target_fps,
                  "LOD store input: while the camera moves, choose each frame's level of detail "
                  "for this frame rate (at rest the frame is the cut at --quality)")
      ->check(above(0.0));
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
                  "`key C`, `wait`, `grab FILE.npy`, `hud FILE.txt` (the heads-up display's text); "
                  "it closes after the last");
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
        "view: this sphstream was built without GLFW or stb (apt-get install libglfw3-dev "
        "libstb-dev, rebuild)");
  });
}

}  // namespace sphstream::app

#endif
