// One frame from particles to image: what render, fly and view do per frame, and what the tests
// and benchmarks call so that they render exactly as the program does. Camera-relative
// ViewParticles of the source's batches (make_view_particles, with the periodic box's clip and
// the tiling's shifts), the depth range (fitted to the particles, or the user's near/far), the
// settings' defaults resolved for this frame (resolve_settings), the renderer, and the check that
// no NaN or infinity reaches an image.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>

#include <glm/glm.hpp>

#include "formats/particle_batch.h"
#include "runtime/core/periodic.h"
#include "runtime/core/renderer.h"
#include "runtime/stream/frame_source.h"

namespace sphstream::runtime {

struct FrameRequest {
  ViewTransform view;
  RenderSettings settings;           // as given: defaults (NaN, "auto") are resolved per frame
  double z_near = 0.0, z_far = 0.0;  // the user's depth range; 0: fitted to the particles
  std::string source_name;           // the input, named in errors
};

// Everything a Frame refers to, kept alive together.
struct PreparedFrame {
  ViewTransform view;
  ViewParticles particles;
  DepthRange depth;
  RenderSettings settings;              // resolved
  double seconds = 0.0;                 // view transform, depth range and resolution
  std::optional<WorldParticles> world;  // set: the frame's particles, and `particles` is empty
  bool fit_depth = false;               // Frame::fit_depth: `depth` holds the user's near/far
  Frame frame() const {
    return {view, particles, depth, settings, world ? &*world : nullptr, fit_depth};
  }
};

// Throws std::invalid_argument for a near plane not in front of the far one, and the
// make_view_particles errors (InputError naming the source) for bad particles.
PreparedFrame prepare_frame(const FrameRequest& request,
                            std::span<const formats::ParticleBatch* const> batches,
                            const PeriodicBox& box = {}, std::span<const glm::dvec3> shifts = {});
PreparedFrame prepare_frame(const FrameRequest& request, const formats::ParticleBatch& batch);
// With `world`, a frame that WorldParticles::applies to may come as WorldParticles instead
// (PreparedFrame::world; for renderers that read them: Renderer::reads_world), when they are the
// cheaper of the two (see frame_pipeline.cpp). With `resident` (Renderer::keeps_nodes), a
// keyed source's frame (SourceFrame::keys) always comes so, keyed, with the depth range (and in
// the volume modes the settings) left to the renderer (Frame::fit_depth): no pass over its
// particles on the host. A fitted transfer-function range spans the values of the originals
// under the source's coarse nodes (SourceFrame::coarse_value_min/max) as well as the particles'.
PreparedFrame prepare_frame(const FrameRequest& request, const SourceFrame& source,
                            bool world = false, bool resident = false);

struct FrameResult {
  RenderResult render;
  DepthRange depth;
  RenderSettings resolved;
  std::uint64_t particles_in_view = 0;
  double view_seconds = 0.0;  // PreparedFrame::seconds
};

// prepare_frame, then the renderer. An image holding NaN or infinity is refused (InputError
// naming the source and the first bad pixel): valid particles cannot produce one, so a value of
// the input overflowed the renderer's arithmetic.
FrameResult render_frame(Renderer& renderer, const FrameRequest& request,
                         const SourceFrame& source);

}  // namespace sphstream::runtime
