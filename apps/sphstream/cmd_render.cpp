// `sphstream render`: one frame of a snapshot or a LOD store, through the GL renderer or the CPU
// reference. The pipeline is: source (read, or LOD cut and pager) → camera-relative
// ViewParticles → depth range → renderer → outputs, each stage timed for --stats. Outputs are
// checked before anything is read (none may be an input; OutputGuard), then each is written to a
// temporary name and all are renamed into place only once every one is written: bad input
// (reported as formats::InputError) or a failed write leaves nothing at any output path.
#include <cmath>
#include <cstdio>
#include <future>
#include <memory>
#include <string>
#include <vector>

#include "apps/sphstream/commands.h"
#include "apps/sphstream/frame_stats.h"
#include "apps/sphstream/option_checks.h"
#include "apps/sphstream/render_options.h"
#include "formats/atomic_file.h"
#include "formats/output_guard.h"
#include "runtime/core/image.h"

namespace sphstream::app {
namespace {

struct RenderCommand {
  RenderOptions look;
  std::string output, raw;
  std::vector<double> eye, look_at;
};

// Without --eye/--look-at the camera looks at the centre of the data's bounding box [lo, hi]
// from +z, far enough for the box's bounding sphere to fill the vertical field of view.
void fit_camera(const glm::dvec3& lo, const glm::dvec3& hi, runtime::Camera& cam, bool have_eye,
                bool have_look) {
  if (have_eye && have_look) return;
  const glm::dvec3 centre = 0.5 * (lo + hi);
  if (!have_look) cam.look_at = centre;
  if (!have_eye) {
    cam.eye = cam.look_at + glm::dvec3(0.0, 0.0, fit_distance(lo, hi, cam.fov_y_deg));
  }
}

void run_render(RenderCommand& c) {
  RenderOptions& o = c.look;
  resolve_look(o);
  formats::OutputGuard guard(o.inputs, o.force);
  if (!c.output.empty()) guard.claim("-o", c.output, formats::OutputKind::Png);
  if (!c.raw.empty()) guard.claim("--raw", c.raw, formats::OutputKind::Npy);
  if (!o.stats.empty()) guard.claim("--stats", o.stats, formats::OutputKind::Json);
  const auto t_start = Clock::now();
  runtime::FrameSource source(o.inputs,
                              source_options(o));  // one frame: no cache, only the root resident
  const double open_seconds = seconds_since(t_start);  // a snapshot is read here, a store's root

  runtime::Camera cam;
  cam.width = o.width;
  cam.height = o.height;
  cam.fov_y_deg = o.fov;
  if (!c.eye.empty()) cam.eye = to_vec3(c.eye);
  if (!c.look_at.empty()) cam.look_at = to_vec3(c.look_at);
  cam.up = to_vec3(o.up);
  cam.z_near = o.z_near;
  cam.z_far = o.z_far;
  glm::dvec3 lo, hi;
  source.support_bounds(lo, hi);
  fit_camera(lo, hi, cam, !c.eye.empty(), !c.look_at.empty());
  const runtime::ViewTransform view = checked_view(cam, o.inputs.front());

  runtime::SourceFrame particles = source.acquire(view, runtime::Fidelity::Exact);
  if (source.is_store() && particles.quality != o.quality)
    std::fprintf(stderr,
                 "sphstream: note: the cut at --quality %g needs more than the %s memory budget "
                 "(about %llu bytes per particle); rendering at --quality %.3g: %llu "
                 "particles\n",
                 o.quality, o.memory.empty() ? "default (half the RAM)" : o.memory.c_str(),
                 static_cast<unsigned long long>(runtime::kRenderBytesPerParticle),
                 particles.quality, static_cast<unsigned long long>(particles.particles));
  const auto renderer = make_renderer(o);
  const runtime::FrameResult frame =
      runtime::render_frame(*renderer, frame_request(o, view), particles);

  const auto t_write = Clock::now();
  std::vector<std::unique_ptr<formats::AtomicFile>> outputs;
  auto staged = [&](const std::string& path) {
    return outputs.emplace_back(std::make_unique<formats::AtomicFile>(path))->temp_path();
  };
  // The PNG (colours and deflate, mostly serial) and the .npy (the kernel's copy of 4 MB into
  // fresh page-cache pages at 1024², and its fsync) are written at once: ~20 ms less at 1024².
  std::future<void> png;
  if (!c.output.empty())
    png = std::async(std::launch::async, [&, path = staged(c.output)] {
      write_image(path, frame.render.image, o.settings, runtime::FileWrite::InPlace);
    });
  if (!c.raw.empty())
    runtime::write_npy(staged(c.raw), frame.render.image, runtime::FileWrite::InPlace);
  if (png.valid()) png.get();  // rethrows what writing it threw
  nlohmann::json stats = frame_stats(frame, particles, view);
  stats["stage_seconds"]["write"] = seconds_since(t_write);
  stats["stage_seconds"]["open"] = open_seconds;
  const auto& info = source.info();
  stats["input"] = {
      {"files", info.files}, {"format", info.format}, {"hsml_convention", info.hsml_convention}};
  if (!o.stats.empty()) write_json(staged(o.stats), stats, runtime::FileWrite::InPlace);
  for (auto& f : outputs) f->commit();

  std::printf("rendered %s, %llu particles (%llu in view), %dx%d %s via %s in %.3f s%s%s\n",
              info.files.empty() ? o.inputs.front().c_str() : info.files.front().c_str(),
              static_cast<unsigned long long>(particles.particles),
              static_cast<unsigned long long>(frame.particles_in_view), o.width, o.height,
              o.mode.c_str(), frame.render.stats.backend.c_str(), seconds_since(t_start),
              c.output.empty() ? "" : " -> ", c.output.c_str());
}

}  // namespace

void add_render_command(CLI::App& app) {
  auto c = std::make_shared<RenderCommand>();
  CLI::App* cmd = app.add_subcommand("render", "Render one frame of an SPH snapshot");
  add_input_options(cmd, c->look);
  cmd->add_option("-o,--output", c->output, "PNG image to write");
  cmd->add_option("--raw", c->raw,
                  "Write the mode's scalar image as float32 .npy: (H,W) column density, or "
                  "(H,W,4) RGBA for dvr/iso/mixed; row 0 = top");
  cmd->add_option("--eye", c->eye, "Camera position X,Y,Z (default: fitted to the data)")
      ->delimiter(',')
      ->expected(3)
      ->check(finite());
  cmd->add_option("--look-at", c->look_at, "Point the camera looks at X,Y,Z (default: data centre)")
      ->delimiter(',')
      ->expected(3)
      ->check(finite());
  add_look_options(cmd, c->look);
  cmd->callback([c] { run_render(*c); });
}

}  // namespace sphstream::app
