// The --stats JSON of the frame pipeline's figures (runtime/stream): a frame's (the renderer's,
// the source's cut and paging, the camera and depth range, the resolved look) and the pager's
// totals. JSON is made here, at the program's edge; the library hands out structs.
#pragma once

#include <nlohmann/json.hpp>

#include "runtime/stream/frame_pipeline.h"
#include "runtime/stream/frame_source.h"

namespace sphstream::app {

nlohmann::json frame_stats(const runtime::FrameResult& f, const runtime::SourceFrame& source,
                           const runtime::ViewTransform& view);
nlohmann::json lod_json(const runtime::LodFrameStats& lod);
// The pager's totals over all frames (null for a snapshot).
nlohmann::json pager_json(const runtime::FrameSource& source);

}  // namespace sphstream::app
