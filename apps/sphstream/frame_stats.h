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
// A frame's error estimates: the cut's displacement in pixels (stores, lod_cut.h) and the 2D
// levels' rel. L2 (column frames, column_lod_error.h); null where a frame has none.
nlohmann::json error_estimate_json(const runtime::FrameResult& f,
                                   const runtime::SourceFrame& source);
// The pager's totals over all frames (null for a snapshot).
nlohmann::json pager_json(const runtime::FrameSource& source);

}  // namespace sphstream::app
