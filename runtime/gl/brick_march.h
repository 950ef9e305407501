// The slab loop of the adaptive grid (brick_renderer.h says what it does), shared by the frames
// whose particles the host prepares (brick_renderer.cpp) and those over parts resident on the
// GPU (resident_bricks.h): they differ only in where each class's particles come from
// (SlabClass, slab_march.h, keyed by slab).
#pragma once

#include <vector>

#include "runtime/core/brick_grid.h"
#include "runtime/core/camera.h"
#include "runtime/core/image.h"
#include "runtime/core/periodic.h"
#include "runtime/core/renderer.h"
#include "runtime/gl/render_context.h"
#include "runtime/gl/slab_march.h"

namespace sphstream::runtime::gl {

inline constexpr int kBrickLevels = BrickGrid::kMaxLevel + 1;
// Supports wider than this many cells of their level take the work-group-per-(particle, slice)
// variant of resample_scatter.comp (as slab_march.h's kSlabLargeRadiusCells).
inline constexpr double kBrickLargeRadiusCells = 16.0;
// Classes (lod · kBrickLevels + level) · 2 + large: a particle is exact in the bricks of each
// level L >= P it reaches, and in the LOD lattice of level P when it also reaches bricks finer
// than P (BrickGridOptions::particle_lod_cells).
inline constexpr int kBrickClasses = 4 * kBrickLevels;

// Resamples, stitches and ray-casts the slabs of `bg` over the classes' particles; `s` resolved,
// `weights`: the particles carry w. Sets stats as brick_renderer.h's render_bricks does (its
// "bricks" stage and the grid's description excepted).
Image march_bricks(RenderContext& rc, const RenderSettings& s, const BrickGrid& bg,
                   const std::vector<SlabClass*>& classes, bool weights, const ClipBox& clip,
                   const Camera& cam, RenderStats& stats);

}  // namespace sphstream::runtime::gl
