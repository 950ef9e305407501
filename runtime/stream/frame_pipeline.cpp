// A frame from particles to image (frame_pipeline.h).
#include "runtime/stream/frame_pipeline.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>
#include <vector>

#include <fmt/format.h>

#include "formats/input_error.h"

namespace sphstream::runtime {
namespace {

// The first particle of a snapshot frame holding a value past what float arithmetic can square
// (|v| > √FLT_MAX ≈ 1.8e19): the renderers work in float camera-relative units, so such a value
// is the likely cause of a non-finite image. Empty for stores (their node batches have no input
// index) and when no value is that large.
std::string overflow_culprit(const SourceFrame& source, const ViewTransform& view) {
  if (source.lod || (source.batches.empty() && source.columns.empty())) return "";
  // The snapshot's particles in input order: its mapped parts one after the other, or its batch.
  std::vector<formats::ParticleColumns> parts = source.columns;
  if (parts.empty()) parts.push_back(formats::columns_of(*source.batches.front()));
  const double limit = std::sqrt(double(std::numeric_limits<float>::max()));
  const glm::dvec3 eye = view.camera().eye;
  auto named = [&](const char* field, std::size_t i, double value) {
    return fmt::format(
        "{}[{}] = {:.3g} is past what the renderer's float arithmetic squares "
        "({:.2g}); ",
        field, i, value, limit);
  };
  // Smoothing lengths and masses first: a huge h also moves a fitted camera far away, so that
  // every position is then huge from the eye.
  std::size_t first = 0;
  for (const formats::ParticleColumns& b : parts) {
    for (std::size_t i = 0; i < b.size(); ++i) {
      if (std::fabs(b.h[i]) > limit) return named("SmoothingLength (h)", first + i, b.h[i]);
      if (std::fabs(b.mass[i]) > limit) return named("Masses", first + i, b.mass[i]);
    }
    first += b.size();
  }
  first = 0;
  for (const formats::ParticleColumns& b : parts) {
    for (std::size_t i = 0; i < b.size(); ++i) {
      const double rel[3] = {b.x[i] - eye.x, b.y[i] - eye.y, b.z[i] - eye.z};
      for (const double r : rel)
        if (std::fabs(r) > limit) return named("Coordinates (from the eye)", first + i, r);
    }
    first += b.size();
  }
  return "";
}

void check_image(const Image& image, const std::string& source, const std::string& culprit) {
  const std::size_t bad = first_non_finite(image);
  if (bad == image.pixels.size()) return;
  const std::size_t total = std::size_t(std::count_if(image.pixels.begin(), image.pixels.end(),
                                                      [](float v) { return !std::isfinite(v); }));
  const std::size_t pixel = bad / std::size_t(image.channels);
  throw formats::InputError(
      source, "", -1,
      fmt::format("{}the rendered image would hold {} NaN/infinite values (the first at column "
                  "{}, row {}): a value of the input overflows the renderer's arithmetic; "
                  "nothing written",
                  culprit, total, pixel % std::size_t(image.width),
                  pixel / std::size_t(image.width)));
}

// The depth range (the fitted one, or the user's near/far) and the resolved settings of a frame.
PreparedFrame finish(const FrameRequest& r, ViewParticles particles, DepthRange depth,
                     std::size_t in_view, std::chrono::steady_clock::time_point t0) {
  depth = with_user_depth(depth, r.z_near, r.z_far, in_view);
  RenderSettings resolved = resolve_settings(r.settings, particles, depth);
  PreparedFrame f{r.view, std::move(particles), depth, std::move(resolved), 0.0, std::nullopt};
  f.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return f;
}

PreparedFrame finish(const FrameRequest& r, ViewParticles particles,
                     std::chrono::steady_clock::time_point t0) {
  const DepthRange depth = fit_frame_depth(particles, r.view, r.settings);
  const std::size_t in_view = particles.size();
  return finish(r, std::move(particles), depth, in_view, t0);
}

// A frame of WorldParticles, when the renderer reads them and they are cheaper than a
// ViewParticles copy: they cost a slot of the column preparation and a view transform in each of
// its passes for every particle of the batches, so at least half of those must be in view (a
// tiled box's distant copies are mostly culled), and the parts must be few (each is split into
// chunks of its own).
// Borrowed columns (SourceFrame::columns) are read so whatever is in view: the copy it saves
// costs more than the culled particles' slots.
std::optional<PreparedFrame> world_frame(const FrameRequest& r, const SourceFrame& source,
                                         std::vector<formats::ParticleColumns> parts,
                                         bool borrowed) {
  constexpr std::size_t kMaxParts = 256;
  if (!WorldParticles::applies(r.settings.field) || parts.size() > kMaxParts) return std::nullopt;
  const auto t0 = std::chrono::steady_clock::now();
  WorldParticles world(std::move(parts), r.view, clip_box(source.box, r.view), source.shifts);
  const DepthRange depth = fit_frame_depth(world, r.view, r.settings);
  if (!borrowed && 2 * world.in_view < world.size()) return std::nullopt;
  ViewParticles none;  // only its figures: the clip box, no value range (the column mode's)
  none.clip = world.clip();
  none.value_min = none.value_max = std::numeric_limits<double>::quiet_NaN();
  const std::size_t in_view = world.in_view;
  PreparedFrame f = finish(r, std::move(none), depth, in_view, t0);
  f.world.emplace(std::move(world));
  return f;
}

// A keyed frame for a renderer that keeps its parts resident and fits the depth range itself:
// the parts as they are, whatever their number or how many are in view (the renderer culls).
std::optional<PreparedFrame> resident_frame(const FrameRequest& r, const SourceFrame& source,
                                            std::vector<formats::ParticleColumns> parts) {
  if (!WorldParticles::applies(r.settings.field) || source.keys.size() != parts.size())
    return std::nullopt;
  // The volume modes read each part's density where there is one (m/ρ, the value range): the
  // parts must agree on having it.
  const bool column = r.settings.mode == RenderMode::Column;
  if (!column && !parts.empty() &&
      std::any_of(parts.begin(), parts.end(), [&](const formats::ParticleColumns& c) {
        return c.has_density() != parts.front().has_density();
      }))
    return std::nullopt;
  const auto t0 = std::chrono::steady_clock::now();
  WorldParticles world(std::move(parts), r.view, clip_box(source.box, r.view), source.shifts);
  world.set_keys(source.keys);
  ViewParticles none;  // as world_frame's
  none.clip = world.clip();
  none.value_min = none.value_max = std::numeric_limits<double>::quiet_NaN();
  DepthRange depth;
  depth.z_near = r.z_near;
  depth.z_far = r.z_far;
  depth.empty = false;
  // The column mode's settings need no particle; the volume modes' are the renderer's to resolve.
  RenderSettings resolved = column ? resolve_settings(r.settings, none, depth) : r.settings;
  PreparedFrame f{r.view, std::move(none), depth, std::move(resolved), 0.0, std::nullopt, true};
  f.world.emplace(std::move(world));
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

PreparedFrame prepare_frame(const FrameRequest& asked, const SourceFrame& source, bool world,
                            bool resident) {
  // A fitted range spans the values of the originals under the cut's coarse nodes too.
  FrameRequest request = asked;
  request.settings.lod_value_min = source.coarse_value_min;
  request.settings.lod_value_max = source.coarse_value_max;
  if (world || resident) {
    std::vector<formats::ParticleColumns> columns = source.columns;
    for (const auto& b : source.batches) columns.push_back(formats::columns_of(*b));
    if (resident)
      if (std::optional<PreparedFrame> f = resident_frame(request, source, columns))
        return *std::move(f);
    const bool borrowed = !source.columns.empty();
    if (world)
      if (std::optional<PreparedFrame> f = world_frame(request, source, columns, borrowed))
        return *std::move(f);
  }
  std::vector<const formats::ParticleBatch*> parts;
  for (const auto& b : source.batches) parts.push_back(b.get());
  // Borrowed columns for a frame that reads ViewParticles: copied for it, as a batch.
  std::vector<formats::ParticleBatch> copies;
  for (const formats::ParticleColumns& c : source.columns) copies.push_back(formats::to_batch(c));
  for (const formats::ParticleBatch& b : copies) parts.push_back(&b);
  return prepare_frame(request, parts, source.box, source.shifts);
}

FrameResult render_frame(Renderer& renderer, const FrameRequest& request,
                         const SourceFrame& source) {
  const PreparedFrame p = prepare_frame(request, source, renderer.reads_world(request.settings),
                                        renderer.keeps_nodes(request.settings));
  FrameResult f;
  f.depth = p.depth;
  f.resolved = p.settings;
  f.particles_in_view = p.frame().in_view();
  f.view_seconds = p.seconds;
  f.render = renderer.render(p.frame());
  if (f.render.depth) {  // fitted by the renderer (Frame::fit_depth)
    f.depth = *f.render.depth;
    f.particles_in_view = f.render.stats.particles_in_view;
  }
  if (f.render.settings) f.resolved = *f.render.settings;
  if (first_non_finite(f.render.image) != f.render.image.pixels.size())
    check_image(f.render.image, request.source_name, overflow_culprit(source, request.view));
  return f;
}

}  // namespace sphstream::runtime
