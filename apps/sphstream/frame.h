// One frame from particles to image, shared by `render` and `fly`: camera-relative
// ViewParticles from the source's batches, the depth range (fitted or --near/--far), the
// settings' defaults resolved for this frame, the renderer, and the frame's statistics.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "apps/sphstream/frame_source.h"
#include "apps/sphstream/render_options.h"
#include "runtime/core/renderer.h"

namespace sphstream::app {

struct FrameOutput {
  runtime::RenderResult result;
  runtime::DepthRange depth;
  runtime::RenderSettings resolved;
  std::uint64_t particles_in_view = 0;
  double view_seconds = 0.0;
};

FrameOutput render_frame(runtime::Renderer& renderer, const runtime::ViewTransform& view,
                         const SourceFrame& source, const RenderOptions& o,
                         const std::string& source_name);

// The --stats object of a frame: the renderer's figures, the source's (cut and pager), the
// camera and depth range, the mode and the resolved transfer-function range.
nlohmann::json frame_stats(const FrameOutput& f, const SourceFrame& source,
                           const runtime::ViewTransform& view);

}  // namespace sphstream::app
