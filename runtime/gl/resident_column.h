// Column mode over parts resident on the GPU (gpu_node_cache.h): a frame uploads only the parts
// new to the cache, and the host's work is per part, not per particle. Per part the host makes
// the view transform of its origin in double and a table entry per extent; compute passes
// (shaders/column_place.comp), a dispatch per arena block, fit the depth range, place the
// footprints on their levels (column_splats.h's rule, in float) and sort them into buckets,
// which ColumnLevels draws as the host-prepared path does. The image is that path's up to float
// rounding of the footprints (a level chosen differently at a threshold) and the order of each
// pixel's sums. Frames are splatted in parts of at most part_size particles: per part the host
// reads back its bucket counts (a wait for the GPU) before placing its splats.
#pragma once

#include <cstddef>

#include "runtime/core/column_splats.h"
#include "runtime/core/image.h"
#include "runtime/core/renderer.h"
#include "runtime/gl/gpu_node_cache.h"
#include "runtime/gl/render_context.h"

namespace sphstream::runtime::gl {

struct ResidentColumnResult {
  Image image;
  DepthRange depth;  // fitted (with the user's near and far: Frame::fit_depth)
  std::size_t in_view = 0;
};

// A frame of keyed WorldParticles (WorldParticles::keys, Frame::fit_depth), splatted in parts of
// at most part_size particles. Sets stats: stage_seconds (upload, depth, prepare, splat,
// readback), particles_in_view, particle_pixel_pairs, extra: splat_levels, splats_clipped,
// prepare_parts, lod_error_estimate and gpu_cache (the cache's figures for this frame).
// Throws std::invalid_argument when the user's near is not in front of the far plane.
ResidentColumnResult render_resident_column(RenderContext& rc, GpuNodeCache& cache,
                                            const Frame& frame, RenderStats& stats,
                                            std::size_t part_size = kColumnPart);

}  // namespace sphstream::runtime::gl
