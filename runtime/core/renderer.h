// Renderer: the interface the CPU reference (runtime/reference) and the GL renderer
// (runtime/gl) both implement, and the statistics they report.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "runtime/core/camera.h"
#include "runtime/core/image.h"
#include "runtime/core/render_settings.h"
#include "runtime/core/view_particles.h"
#include "runtime/core/world_particles.h"

namespace sphstream::runtime {

struct RenderStats {
  std::string backend;                          // "reference" | "gl" | "cpu"
  std::string device;                           // GL_RENDERER string, or "cpu (N threads)"
  std::string backend_reason;                   // why `--backend auto` chose it ("" otherwise)
  std::map<std::string, double> stage_seconds;  // wall time per stage, e.g. "resample", "raycast"
  std::uint64_t particles_in_view = 0;
  std::uint64_t particles_resampled = 0;   // (particle, slab) assignments processed
  std::uint64_t particle_pixel_pairs = 0;  // column mode: kernel evaluations
  int grid_columns = 0, grid_rows = 0, grid_slices = 0;
  int slabs_total = 0, slabs_processed = 0, slabs_skipped = 0;
  std::uint64_t gpu_bytes = 0;  // peak GPU memory the renderer allocated
  nlohmann::json extra;         // backend-specific figures

  nlohmann::json to_json() const;
};

struct RenderResult {
  Image image;  // image.h: 1 channel (column) or RGBA (dvr, iso, mixed)
  RenderStats stats;
  // The depth range the renderer fitted itself (Frame::fit_depth), and the particles it found
  // in view then (stats.particles_in_view).
  std::optional<DepthRange> depth;
  // The settings as the renderer resolved them, where it did (Frame::fit_depth: the frame's
  // settings are then the user's).
  std::optional<RenderSettings> settings;
};

// What a renderer is handed for one frame. `depth` is the fitted or user-given [near, far];
// `settings` has its NaN defaults already resolved (resolve_settings).
struct Frame {
  const ViewTransform& view;
  const ViewParticles& particles;
  DepthRange depth;
  const RenderSettings& settings;
  // Set for a renderer that reads the batches themselves (Renderer::reads_world): these are the
  // frame's particles, and `particles` holds none of them.
  const WorldParticles* world = nullptr;
  // Set for a renderer that keeps the parts resident (Renderer::keeps_nodes) and `world` keyed
  // (WorldParticles::keys): the depth range is the renderer's to fit, on its device, and
  // `depth` holds only the user's near and far (0: fitted). No pass over the particles was made
  // on the host; world->in_view is 0. In the volume modes `settings` are the user's, unresolved:
  // the renderer resolves them from what it finds (RenderResult::settings).
  bool fit_depth = false;
  std::size_t in_view() const { return world ? world->in_view : particles.size(); }
  const ClipBox& clip() const { return world ? world->clip() : particles.clip; }
};

class Renderer {
 public:
  virtual ~Renderer() = default;
  virtual RenderResult render(const Frame& frame) = 0;
  // Whether frames of these settings may come as WorldParticles (Frame::world) when
  // WorldParticles::applies to their field.
  virtual bool reads_world(const RenderSettings&) const { return false; }
  // Whether frames of these settings may come with keyed WorldParticles and the depth range
  // left to the renderer (Frame::fit_depth): it keeps the parts resident between frames, so a
  // frame's host work follows its parts, not their particles.
  virtual bool keeps_nodes(const RenderSettings&) const { return false; }
};

// The depth range of a frame as the program fits it: fit_depth_range (view_particles.h) with the
// perspective grid's κ = 2 tan(θ/2)/rows of the camera and the widening s.min_h_cells (one
// function, so tests and benchmarks prepare frames exactly as `render` does); z_uniform only for
// the modes with slices, not the column mode.
DepthRange fit_frame_depth(const ViewParticles& p, const ViewTransform& view,
                           const RenderSettings& s);
// The same for WorldParticles; sets w.in_view.
DepthRange fit_frame_depth(WorldParticles& w, const ViewTransform& view, const RenderSettings& s);

// Fills the NaN defaults of `s` (transfer-function range from the particles' values, absorption
// from the depth range); a log range with min <= 0 becomes [max·1e-6, max].
RenderSettings resolve_settings(const RenderSettings& s, const ViewParticles& p,
                                const DepthRange& depth);

// What resolve_settings reads of a frame's particles, for a renderer that finds it on its device
// (resident_slabs.h): how many are in view, whether they carry volumes w, the range of their
// values, and max_opacity_length (opacity_length.h) for settings whose transfer function and
// range are resolved (called only when the absorption is the default's).
struct FrameFigures {
  std::size_t in_view = 0;
  bool volumes = false;
  double value_min = 0.0, value_max = 0.0;
  std::function<double(const RenderSettings&)> opacity_length;
};
RenderSettings resolve_settings(const RenderSettings& s, const FrameFigures& f,
                                const DepthRange& depth);

}  // namespace sphstream::runtime
