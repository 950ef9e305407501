// The volume modes (dvr, iso, mixed) on the adaptive grid over parts resident on the GPU
// (gpu_node_cache.h), as resident_slabs.h does them on the full grid: the depth range and the
// settings from the compute passes' figures (volume_placer.h), then BrickGrid's construction
// from the particles in float on the GPU (shaders/volume_place.comp, passes 5-7): each
// particle's reach (tiles, slabs, particle level), the smallest h per brick (the host makes the
// levels from those, as BrickGrid does), and the particle's entries in the classes it joins,
// bucketed by its first slab, so that a slab's particles of a class are one range of its
// buckets. Then brick_march.h's slab loop, as for host-prepared frames.
// The image is the host-prepared frame's up to float rounding; a brick whose smallest h differs
// in float (a particle's reach ending within float rounding of a brick's edge) may take another
// level, which changes its samples by that level's discretisation error.
#pragma once

#include <cstddef>

#include "runtime/core/renderer.h"
#include "runtime/gl/gpu_node_cache.h"
#include "runtime/gl/render_context.h"
#include "runtime/gl/resident_slabs.h"

namespace sphstream::runtime::gl {

// A frame of keyed WorldParticles (Frame::fit_depth) of the density field, not normalised, in
// dvr, iso or mixed mode on the adaptive grid (resident_slabs.h's conditions). Sets stats as
// render_bricks does, and extra: dispatches and gpu_cache. The entry arrays hold at most
// max_candidates particles (0: an SSBO block's). Throws std::invalid_argument when the user's
// near is not in front of the far plane, std::runtime_error when the frame's entries exceed the
// arrays.
ResidentSlabsResult render_resident_bricks(RenderContext& rc, GpuNodeCache& cache,
                                           const Frame& frame, RenderStats& stats,
                                           std::size_t max_candidates = 0);

}  // namespace sphstream::runtime::gl
