// The volume modes (dvr, iso, mixed) on the full grid over parts resident on the GPU
// (gpu_node_cache.h): a frame uploads only the parts new to the cache, and the host's work is
// per part, per slab and per slice, not per particle. What the host does for a frame of
// ViewParticles is done by compute passes over the resident parts (shaders/volume_place.comp,
// a dispatch per arena block):
//   - the depth range (depth_fit.h's rule, uniform slices near the eye included), the range of
//     the particles' densities and the default absorption's opacity length (opacity_length.h):
//     the settings are resolved from these as resolve_settings does for ViewParticles;
//   - the candidates of the slabs, classed as slab_renderer.cpp's prepare_particles classes
//     them (level of detail, large supports) and bucketed by the first slice their support
//     reaches: a slab's candidates of a class are then one range of its buckets (those in front
//     of the slab's last slice, from the first whose farthest support back reaches the slab);
// then the slab loop of slab_march.h resamples and ray-casts them as for host-prepared frames.
// The candidate arrays hold at most one SSBO block (the slabs' candidates are written for a
// group of slabs at a time when the frame's exceed it).
// The image is the host-prepared frame's up to float rounding: positions made view-relative in
// float per part, a level of detail chosen differently at a threshold, the order of the sums.
#pragma once

#include <cstddef>

#include "runtime/core/image.h"
#include "runtime/core/renderer.h"
#include "runtime/gl/gpu_node_cache.h"
#include "runtime/gl/render_context.h"

namespace sphstream::runtime::gl {

struct ResidentSlabsResult {
  Image image;
  DepthRange depth;         // fitted (with the user's near and far: Frame::fit_depth)
  RenderSettings settings;  // resolved from what the passes found
  std::size_t in_view = 0;
};

// A frame of keyed WorldParticles (Frame::fit_depth) of the density field, not normalised, in
// dvr, iso or mixed mode on the full grid. Its parts carry their densities, or none does (no
// volumes w then, as for ViewParticles without density). Sets stats as render_slabs does, and
// extra: dispatches, slab_groups and gpu_cache. The candidate arrays hold at most
// max_candidates particles (0: an SSBO block's; tests make it small). Throws
// std::invalid_argument when the user's near is not in front of the far plane,
// std::runtime_error when one slab's candidates exceed the arrays.
ResidentSlabsResult render_resident_slabs(RenderContext& rc, GpuNodeCache& cache,
                                          const Frame& frame, RenderStats& stats,
                                          std::size_t max_candidates = 0);

}  // namespace sphstream::runtime::gl
