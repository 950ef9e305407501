// A frame's parts resident on the GPU (gpu_node_cache.h) as the compute passes over them read
// them: shared by the column mode (resident_column.h) and the volume modes (resident_slabs.h).
// Per part the host makes the view transform of its origin in double (float after), and a table
// entry per extent of it in the arena; one dispatch then takes every range of the frame's parts
// an arena block holds, a work group finding its range by binary search on their first groups
// (the shaders' Range: column_place.comp, volume_place.comp).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "runtime/core/renderer.h"
#include "runtime/gl/gl_program.h"
#include "runtime/gl/gpu_node_cache.h"
#include "runtime/gl/render_context.h"

namespace sphstream::runtime::gl {

// One dispatch's most particles: 65 535 work groups of 64 (the resident passes and the
// classes' resampling windows over the candidate arrays).
inline constexpr std::size_t kMaxDispatchParticles = std::size_t(65535) * 64;

// The shaders' Range (std430: 32 bytes): particles [first, first + count) of the block, from
// work group group_begin of the dispatch on, 64 a group, of a part whose origin is at `offset`
// in view space (its periodic shift included).
struct RangeEntry {
  std::uint32_t first, count, group_begin, pad;
  float offset[4];
};
static_assert(sizeof(RangeEntry) == 32);

// One dispatch: entries [range_begin, range_begin + ranges) of the table, all in one block,
// `groups` work groups.
struct RangeDispatch {
  std::uint32_t block;
  std::size_t range_begin, ranges, groups;
};

// A part of the frame's particles (at most the cap make_resident_parts was given): its
// dispatches, one per block it reaches.
struct RangePart {
  std::vector<RangeDispatch> dispatches;
  std::size_t groups = 0;
};

struct ResidentParts {
  std::vector<RangeEntry> table;
  std::vector<RangePart> parts;
  std::size_t particles = 0;  // in all the frame's parts, culled ones included
};

// The frame's parts (frame.world, keyed) acquired in the cache, between its begin_frame and
// end_frame, and cut into parts of at most `cap` particles (and 65 535 work groups).
ResidentParts make_resident_parts(GpuNodeCache& cache, const Frame& frame, std::size_t cap);

// Uploads the table and binds it at `binding`; returns its buffer (to bind again).
const Buffer& bind_range_table(RenderContext& rc, const ResidentParts& parts, GLuint binding);

// Runs `program` over the part's dispatches: each binds the block's positions at binding 0 and
// its masses and densities at 1, and sets u_range_begin, u_range_count and u_group_base (the
// dispatch's first work group within the part). Returns the dispatches made.
std::size_t dispatch_ranges(const Program& program, const RangePart& part, const GpuArena& arena);

// u_rot (world to view rotation: columns the view axes' world components) and u_frustum (tan_x,
// tan_y, 1/√(1 + tan_x²), 1/√(1 + tan_y²)) of the placement shaders: their part-relative
// positions to view space and the frustum test of world_particles.h's FrustumTest.
void set_view_uniforms(const Program& program, const ViewTransform& view);

// The GpuNodeCache's figures of this frame into stats.extra (uploaded_bytes, gpu_cache).
void record_cache_stats(const GpuNodeCache& cache, RenderStats& stats);

}  // namespace sphstream::runtime::gl
