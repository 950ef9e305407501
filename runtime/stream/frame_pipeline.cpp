// A frame from particles to image (frame_pipeline.h).
#include "runtime/stream/frame_pipeline.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <vector>

#include <fmt/format.h>

#include "formats/input_error.h"

namespace sphstream::runtime {
namespace {

void check_image(const Image& image, const std::string& source) {
  const std::size_t bad = first_non_finite(image);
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

// The depth range and resolved settings of particles already in view space.
PreparedFrame finish(const FrameRequest& r, ViewParticles particles,
                     std::chrono::steady_clock::time_point t0) {
  DepthRange depth = fit_frame_depth(particles, r.view, r.settings);
  if (r.z_near > 0.0) depth.z_near = r.z_near, depth.z_uniform = 0.0;  // the user's near
  if (r.z_far > 0.0) depth.z_far = r.z_far;
  if ((r.z_near > 0.0 || r.z_far > 0.0) && !(depth.z_far > depth.z_near))
    throw std::invalid_argument("--near must be smaller than --far");
  if (r.z_near > 0.0 && r.z_far > 0.0) depth.empty = particles.size() == 0;
  RenderSettings resolved = resolve_settings(r.settings, particles, depth);
  PreparedFrame f{r.view, std::move(particles), depth, std::move(resolved)};
  f.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return f;
}

}  // namespace

PreparedFrame prepare_frame(const FrameRequest& request,
                            std::span<const formats::ParticleBatch* const> batches,
                            const PeriodicBox& box, std::span<const glm::dvec3> shifts) {
  const auto t0 = std::chrono::steady_clock::now();
  return finish(request,
                make_view_particles(batches, request.view, request.settings.field,
                                    request.source_name, clip_box(box, request.view), shifts),
                t0);
}

PreparedFrame prepare_frame(const FrameRequest& request, const formats::ParticleBatch& batch) {
  const auto t0 = std::chrono::steady_clock::now();
  return finish(
      request,
      make_view_particles(batch, request.view, request.settings.field, request.source_name), t0);
}

PreparedFrame prepare_frame(const FrameRequest& request, const SourceFrame& source) {
  std::vector<const formats::ParticleBatch*> parts;
  for (const auto& b : source.batches) parts.push_back(b.get());
  return prepare_frame(request, parts, source.box, source.shifts);
}

FrameResult render_frame(Renderer& renderer, const FrameRequest& request,
                         const SourceFrame& source) {
  const PreparedFrame p = prepare_frame(request, source);
  FrameResult f;
  f.depth = p.depth;
  f.resolved = p.settings;
  f.particles_in_view = p.particles.size();
  f.view_seconds = p.seconds;
  f.render = renderer.render(p.frame());
  check_image(f.render.image, request.source_name);
  return f;
}

}  // namespace sphstream::runtime
