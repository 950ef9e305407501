// `sphstream fly`: a camera path (keyframes from a JSON file, or an orbit) rendered to numbered
// frames, optionally encoded to a video with ffmpeg. From a LOD store, each frame's cut is
// served by the pager: nodes stay cached from frame to frame, the next frame's cut is loaded
// while the current one renders, and with --stand-ins a frame never waits (missing nodes are
// drawn as their resident ancestors, as an interactive viewer would). With --target-ms each
// frame's level of detail is chosen for a frame-time target (runtime/stream/frame_budget.h).
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <optional>
#include <regex>
#include <string>
#include <vector>

#include "apps/sphstream/commands.h"
#include "apps/sphstream/frame_stats.h"
#include "apps/sphstream/option_checks.h"
#include "apps/sphstream/render_options.h"
#include "formats/output_guard.h"
#include "runtime/core/camera_path.h"
#include "runtime/core/image.h"
#include "runtime/stream/frame_budget.h"

namespace sphstream::app {
namespace {

struct FlyCommand {
  RenderOptions look;
  std::string output, raw, path, video, cache, resident = "64M";
  bool orbit = false, stand_ins = false, no_prefetch = false;
  double orbit_radius = 0.0, orbit_elevation = 20.0, fps = 30.0, target_ms = 0.0;
  std::vector<double> look_at;
  int frames = 60;
};

// A printf pattern with exactly one integer directive (%d, %04d, ...) and no other '%'.
void check_pattern(const std::string& p, const char* option) {
  static const std::regex one(R"(^[^%]*%0?[0-9]*d[^%]*$)");
  if (!std::regex_match(p, one))
    throw std::invalid_argument(std::string(option) + " " + p +
                                ": needs one frame-number directive such as %04d");
}

std::string frame_name(const std::string& pattern, int k) {
  std::vector<char> buf(pattern.size() + 32);
  std::snprintf(buf.data(), buf.size(), pattern.c_str(), k);
  return buf.data();
}

void make_parent(const std::string& file) {
  const auto parent = std::filesystem::path(file).parent_path();
  if (!parent.empty()) std::filesystem::create_directories(parent);
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

runtime::CameraPath make_path(const FlyCommand& c, const runtime::FrameSource& source) {
  if (!c.path.empty()) return runtime::CameraPath::load(c.path);
  glm::dvec3 lo, hi;
  source.support_bounds(lo, hi);
  const glm::dvec3 centre = c.look_at.empty() ? 0.5 * (lo + hi) : to_vec3(c.look_at);
  // Default radius: the whole bounding sphere in the vertical field of view (as render does).
  const double radius = c.orbit_radius > 0.0 ? c.orbit_radius : fit_distance(lo, hi, c.look.fov);
  return runtime::CameraPath::orbit(centre, radius, c.orbit_elevation, c.look.fov);
}

void encode_video(const FlyCommand& c) {
  const std::string cmd = "ffmpeg -loglevel error -y -framerate " + std::to_string(c.fps) +
                          " -i '" + c.output +
                          "' -pix_fmt yuv420p -vf 'pad=ceil(iw/2)*2:ceil(ih/2)*2' '" + c.video +
                          ".tmp.mp4' && mv '" + c.video + ".tmp.mp4' '" + c.video + "'";
  if (std::system(cmd.c_str()) != 0)
    throw std::runtime_error(c.video + ": ffmpeg failed (command: " + cmd + ")");
}

void run_fly(FlyCommand& c) {
  RenderOptions& o = c.look;
  resolve_look(o);
  if (c.path.empty() == !c.orbit) throw std::invalid_argument("give one of --path FILE or --orbit");
  if (c.output.empty() && c.raw.empty() && c.video.empty())
    throw std::invalid_argument("nothing to write: give -o PATTERN.png and/or --raw PATTERN.npy");
  if (!c.video.empty() && c.output.empty())
    throw std::invalid_argument("--video encodes the PNG frames: give -o PATTERN.png too");
  if (!c.video.empty() && std::system("command -v ffmpeg > /dev/null 2>&1") != 0)
    throw std::invalid_argument("--video needs ffmpeg (apt-get install ffmpeg)");
  if (!c.output.empty()) check_pattern(c.output, "-o");
  if (!c.raw.empty()) check_pattern(c.raw, "--raw");
  {
    std::vector<std::string> inputs = o.inputs;
    if (!c.path.empty()) inputs.push_back(c.path);
    formats::OutputGuard guard(inputs, o.force);
    for (int k = 0; k < c.frames; ++k) {
      if (!c.output.empty()) guard.claim("-o", frame_name(c.output, k), formats::OutputKind::Png);
      if (!c.raw.empty()) guard.claim("--raw", frame_name(c.raw, k), formats::OutputKind::Npy);
    }
    if (!c.video.empty()) guard.claim("--video", c.video, formats::OutputKind::Video);
    if (!o.stats.empty()) guard.claim("--stats", o.stats, formats::OutputKind::Json);
  }

  const auto t_start = Clock::now();
  runtime::SourceOptions so = source_options(o);
  so.cache_bytes = c.cache.empty() ? physical_memory() / 4 : size_option("--cache", c.cache, true);
  so.resident_bytes = size_option("--resident", c.resident, true);
  runtime::FrameSource source(o.inputs, so);
  const runtime::CameraPath path = make_path(c, source);
  const std::vector<double> times = path.frame_times(c.frames);
  auto view_at = [&](double t) {
    const runtime::CameraKey k = path.at(t);
    runtime::Camera cam;
    cam.eye = k.eye;
    cam.look_at = k.look_at;
    cam.up = k.up;
    cam.fov_y_deg = k.fov_y_deg;
    cam.width = o.width;
    cam.height = o.height;
    cam.z_near = o.z_near;
    cam.z_far = o.z_far;
    return runtime::ViewTransform(cam);
  };
  if (!c.output.empty()) make_parent(frame_name(c.output, 0));
  if (!c.raw.empty()) make_parent(frame_name(c.raw, 0));

  // --target-ms: the particle budget per frame from a cost model fitted as frames render.
  std::optional<runtime::FrameBudget> budget;
  if (c.target_ms > 0.0) budget = frame_budget(source, o, c.target_ms / 1000.0, "--target-ms");
  std::optional<runtime::Camera> last_camera;
  // Resting: the camera moved by less than 1e-9 of its distance to what it looks at (a path's
  // interpolation of equal keyframes is equal only to rounding).
  auto same_camera = [](const runtime::Camera& a, const runtime::Camera& b) {
    const double d = 1e-9 * glm::length(a.look_at - a.eye);
    return glm::length(a.eye - b.eye) <= d && glm::length(a.look_at - b.look_at) <= d &&
           glm::length(a.up - b.up) <= 1e-9 && std::abs(a.fov_y_deg - b.fov_y_deg) <= 1e-9;
  };

  const auto renderer = make_renderer(o);
  const bool tty = ::isatty(::fileno(stderr));  // a progress line only on a terminal
  nlohmann::json frames = nlohmann::json::array();
  std::vector<double> frame_seconds, read_seconds;
  int coarsened = 0;
  std::string backend = o.backend;  // the one the frames took (auto: the first frame's)
  for (int k = 0; k < int(times.size()); ++k) {
    const auto t0 = Clock::now();
    const runtime::ViewTransform view = view_at(times[k]);
    const bool resting = last_camera && same_camera(*last_camera, view.camera());
    last_camera = view.camera();
    std::uint64_t particle_budget = 0;
    if (budget) source.set_particle_budget(particle_budget = budget->next(resting));
    const runtime::SourceFrame particles =
        source.acquire(view, c.stand_ins ? runtime::Fidelity::Available : runtime::Fidelity::Exact);
    if (!c.no_prefetch && k + 1 < int(times.size())) source.prefetch(view_at(times[k + 1]));
    coarsened += source.is_store() && particles.quality != o.quality;
    const runtime::FrameRequest request =
        budget ? frame_request(o, view, *budget) : frame_request(o, view);
    const runtime::FrameResult out = runtime::render_frame(*renderer, request, particles);
    const double pipeline_seconds = seconds_since(t0);  // what the target is for: no writes
    nlohmann::json budget_stats;
    if (budget) {
      budget_stats = {{"target_seconds", budget->target()},
                      {"particle_budget", particle_budget},
                      {"predicted_seconds", budget->predict(particles.particles)},
                      {"measured_seconds", pipeline_seconds},
                      {"quality", particles.quality},
                      {"grid_scale", budget->grid_scale()},
                      {"grid_cell", request.settings.grid_cell_factor},
                      {"resting", resting},
                      {"error_estimate", error_estimate_json(out, particles)}};
      if (k > 0) budget->observe(particles.particles, pipeline_seconds);  // frame 0: warm-up
      budget_stats["model"] = {{"fixed_seconds", budget->fixed_seconds()},
                               {"seconds_per_particle", budget->seconds_per_particle()}};
    }
    if (!c.output.empty()) write_image(frame_name(c.output, k), out.render.image, o.settings);
    if (!c.raw.empty()) runtime::write_npy(frame_name(c.raw, k), out.render.image);
    nlohmann::json fs = frame_stats(out, particles, view);
    if (k == 0) backend = out.render.stats.backend;
    fs["frame"] = k;
    fs["time"] = times[k];
    fs["frame_seconds"] = seconds_since(t0);
    if (budget) fs["budget"] = std::move(budget_stats);
    frame_seconds.push_back(seconds_since(t0));
    read_seconds.push_back(particles.seconds);
    frames.push_back(std::move(fs));
    if (tty) std::fprintf(stderr, "\rfly: frame %d/%zu", k + 1, times.size());
  }
  if (tty) std::fprintf(stderr, "\n");
  source.wait_idle();
  if (!c.video.empty()) encode_video(c);

  const double total = seconds_since(t_start);
  nlohmann::json summary = {{"frames", times.size()},
                            {"total_seconds", total},
                            {"frames_per_second", times.size() / total},
                            {"median_frame_seconds", median(frame_seconds)},
                            {"median_read_seconds", median(read_seconds)},
                            {"frames_coarsened_to_budget", coarsened},
                            {"stand_ins", c.stand_ins},
                            {"prefetch", !c.no_prefetch}};
  if (source.is_store()) summary["pager"] = pager_json(source);
  if (!o.stats.empty()) write_json(o.stats, {{"summary", summary}, {"frames", frames}});
  std::printf(
      "fly: %zu frames of %s, %dx%d %s via %s in %.2f s (%.3g frames/s, median frame %.3f "
      "s, of which reading %.3f s)\n",
      times.size(), o.inputs.front().c_str(), o.width, o.height, o.mode.c_str(), backend.c_str(),
      total, times.size() / total, median(frame_seconds), median(read_seconds));
  if (source.is_store()) {
    const nlohmann::json p = pager_json(source);
    std::printf(
        "  pager: %llu nodes resident (top levels), %llu read, %.1f MB decoded, cache %.1f of "
        "%.1f MB, %llu evictions%s\n",
        p["resident_nodes"].get<unsigned long long>(), p["nodes_read"].get<unsigned long long>(),
        p["bytes_decoded"].get<double>() / 1e6, p["cache_bytes"].get<double>() / 1e6,
        p["cache_capacity_bytes"].get<double>() / 1e6, p["evictions"].get<unsigned long long>(),
        coarsened ? "; some frames coarsened to the --memory budget" : "");
  }
}

}  // namespace

void add_fly_command(CLI::App& app) {
  auto c = std::make_shared<FlyCommand>();
  CLI::App* cmd = app.add_subcommand(
      "fly", "Render a camera path (keyframes or an orbit) to numbered frames or a video");
  add_input_options(cmd, c->look);
  cmd->add_option("-o,--output", c->output,
                  "PNG frames, a printf pattern with the frame number: frames/f%04d.png");
  cmd->add_option("--raw", c->raw, "float32 .npy frames, a pattern like frames/f%04d.npy");
  cmd->add_option("--path", c->path,
                  "Camera path: JSON keyframes {\"keyframes\": [{\"time\": 0, \"eye\": [x,y,z], "
                  "\"look_at\": [x,y,z], \"up\": [x,y,z], \"fov\": deg}, ...]}");
  cmd->add_flag("--orbit", c->orbit, "Camera path: one turn around --look-at (or the data centre)");
  cmd->add_option("--orbit-radius", c->orbit_radius,
                  "Orbit radius (default: the data's bounding sphere fills the field of view)")
      ->check(at_least(0.0));
  cmd->add_option("--orbit-elevation", c->orbit_elevation,
                  "Orbit elevation above the xz-plane, degrees")
      ->check(open_between(-90.0, 90.0))
      ->capture_default_str();
  cmd->add_option("--look-at", c->look_at, "Orbit centre X,Y,Z")
      ->delimiter(',')
      ->expected(3)
      ->check(finite());
  cmd->add_option("--frames", c->frames, "Number of frames")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  cmd->add_option("--cache", c->cache,
                  "LOD store input: node cache kept between frames, like 2G (default a quarter "
                  "of the RAM; 0 = none)");
  cmd->add_option("--resident", c->resident,
                  "LOD store input: top tree levels kept loaded as stand-ins (0: the root only)")
      ->capture_default_str();
  cmd->add_flag("--stand-ins", c->stand_ins,
                "LOD store input: never wait for loads; draw missing nodes as their resident "
                "ancestors (mass-conserving) while they load");
  cmd->add_flag("--no-prefetch", c->no_prefetch,
                "LOD store input: do not load the next frame's nodes while rendering");
  cmd->add_option("--target-ms", c->target_ms,
                  "LOD store input: choose each frame's level of detail (λ; on the adaptive grid "
                  "also the grid's cell) for this frame time (milliseconds; a still camera refines "
                  "up to --quality and --grid-cell); per-frame figures in --stats under \"budget\"")
      ->check(above(0.0));
  cmd->add_option("--video", c->video, "Encode the PNG frames to this video with ffmpeg");
  cmd->add_option("--fps", c->fps, "Video frame rate")->check(above(0.0))->capture_default_str();
  add_look_options(cmd, c->look);
  cmd->callback([c] { run_fly(*c); });
}

}  // namespace sphstream::app
