#include "apps/sphstream/frame.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "formats/input_error.h"

namespace sphstream::app {
namespace {

// An image is never written with NaN or infinity in it: valid particles cannot produce them, so
// one there means a value of the input overflowed the renderer's arithmetic (float32 on the GPU),
// e.g. a smoothing length of 1e39. Refused naming the input and the first bad pixel.
void check_image(const runtime::Image& image, const std::string& source) {
  const std::size_t bad = runtime::first_non_finite(image);
  if (bad == image.pixels.size()) return;
  const std::size_t total = std::size_t(std::count_if(image.pixels.begin(), image.pixels.end(),
                                                      [](float v) { return !std::isfinite(v); }));
  const std::size_t pixel = bad / std::size_t(image.channels);
  throw formats::InputError(
      source, "", -1,
      fmt::format("the rendered image would hold {} NaN/infinite values (the first at column {}, "
                  "row {}): a value of the input overflows the renderer's arithmetic; nothing "
                  "written",
                  total, pixel % std::size_t(image.width), pixel / std::size_t(image.width)));
}

}  // namespace

FrameOutput render_frame(runtime::Renderer& renderer, const runtime::ViewTransform& view,
                         const SourceFrame& source, const RenderOptions& o,
                         const std::string& source_name) {
  FrameOutput f;
  const auto t0 = Clock::now();
  std::vector<const formats::ParticleBatch*> parts;
  for (const auto& b : source.batches) parts.push_back(b.get());
  const runtime::ViewParticles particles =
      runtime::make_view_particles(parts, view, o.settings.field, source_name,
                                   runtime::clip_box(source.box, view), source.shifts);
  runtime::DepthRange depth = runtime::fit_frame_depth(particles, view, o.settings);
  if (o.z_near > 0.0) depth.z_near = o.z_near, depth.z_uniform = 0.0;  // the user's near
  if (o.z_far > 0.0) depth.z_far = o.z_far;
  if ((o.z_near > 0.0 || o.z_far > 0.0) && !(depth.z_far > depth.z_near))
    throw std::invalid_argument("--near must be smaller than --far");
  if (o.z_near > 0.0 && o.z_far > 0.0) depth.empty = particles.size() == 0;
  f.view_seconds = seconds_since(t0);
  f.depth = depth;
  f.particles_in_view = particles.size();
  f.resolved = runtime::resolve_settings(o.settings, particles, depth);
  f.result = renderer.render({view, particles, depth, f.resolved});
  check_image(f.result.image, source_name);
  return f;
}

nlohmann::json frame_stats(const FrameOutput& f, const SourceFrame& source,
                           const runtime::ViewTransform& view) {
  nlohmann::json stats = f.result.stats.to_json();
  if (!source.lod.is_null()) stats["lod"] = source.lod;
  stats["stage_seconds"]["read"] = source.seconds;
  stats["stage_seconds"]["view_transform"] = f.view_seconds;
  stats["particles_read"] = source.particles;
  if (source.box_copies > 0)
    stats["periodic"] = {{"tiled", true}, {"box_copies", source.box_copies}};
  if (source.box.enabled())
    stats["periodic"] = {{"box_size", source.box.size},
                         {"box_lo", {source.box.lo.x, source.box.lo.y, source.box.lo.z}},
                         {"images", source.periodic_images}};
  const runtime::Camera& cam = view.camera();
  stats["camera"] = {{"eye", {cam.eye.x, cam.eye.y, cam.eye.z}},
                     {"look_at", {cam.look_at.x, cam.look_at.y, cam.look_at.z}},
                     {"up", {cam.up.x, cam.up.y, cam.up.z}},
                     {"fov_y_deg", cam.fov_y_deg},
                     {"width", cam.width},
                     {"height", cam.height},
                     {"near", f.depth.z_near},
                     {"far", f.depth.z_far}};
  stats["mode"] = runtime::mode_name(f.resolved.mode);
  stats["kernel"] = runtime::kernel_name(f.resolved.kernel);
  stats["tf_range"] = {f.resolved.range_min, f.resolved.range_max};
  if (f.resolved.mode != runtime::RenderMode::Column) {
    stats["tf"] = f.resolved.tf;  // "auto" resolved
    stats["absorption"] = f.resolved.absorption;
    stats["emission"] = f.resolved.emission;
    stats["coverage"] = f.resolved.coverage;
  }
  return stats;
}

}  // namespace sphstream::app
