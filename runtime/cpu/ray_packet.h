// The cpu backend's ray march (cpu_volume.cpp). All rays of a 16×16 tile cross the same brick of
// a slab, at the same slices with the same step, so they are marched together, one vector lane
// per ray: slice by slice, each lane takes its bilinear sample of the brick's lattice and
// composites its segment, in float, with inline polynomial log and exp (fast_math.h) so that GCC
// vectorises the whole segment (glibc's log and exp, called once per segment, were a third of the
// scalar march). The formulas are brick_march.h's and compositing.h's; the state is
// compositing.glsl's (opacity A = 1 − T, so a faint ray keeps its digits). A segment that crosses
// an iso value leaves the vector path for that lane: it is composited in double by
// composite_ray_segment, with the normal of SegmentGradient, exactly as the reference does.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "runtime/core/brick_grid.h"
#include "runtime/core/image.h"
#include "runtime/core/periodic.h"
#include "runtime/core/render_settings.h"
#include "runtime/core/transfer_function.h"
#include "runtime/cpu/cpu_bricks.h"

namespace sphstream::runtime::cpu {

class TileMarcher {
 public:
  TileMarcher(const BrickGrid& bg, const CpuSlab& slab, const RenderSettings& s,
              const Classifier& tf, const ClipBox& clip, bool normalize, bool coverage);

  // Marches the rays of tile (tx, ty) still above the transmittance floor through the tile's
  // brick of the slab built last; returns the samples taken, and sets `live` when a ray of the
  // tile is still above the floor afterwards. The rays' state is the image itself (RGBA:
  // premultiplied colour and opacity, all 0 before the first slab), so no buffer beside it is
  // allocated and copied per frame (fresh pages cost ~10 µs each to fault in on this machine).
  std::uint64_t march(int tx, int ty, Image& rays, bool& live) const;

  const BrickGrid& bg;
  const CpuSlab& slab;
  const RenderSettings& s;
  const Classifier& tf;
  const ClipBox& clip;
  const bool normalize, coverage;
  const float emission, absorption, min_transmittance;
  float coordinate_scale, coordinate_offset;  // t(v) = f(v)·scale + offset, f = ln or identity
  // The baked table by channel (Classifier::baked() interleaves them), so that each lookup is a
  // gather with a 4-byte stride.
  std::vector<float> table_r, table_g, table_b, table_a;
  std::vector<float> dir_u, dir_v;  // per column and row: the ray direction d = (u, v, 1)
  // Per brick level and local index 0 … 15 in a tile: the lattice cell and fraction.
  struct LatticeCoordinate {
    int cell;
    float fraction;
  };
  std::array<std::array<LatticeCoordinate, BrickGrid::kTile>, BrickGrid::kMaxLevel + 1> lattice;
};

}  // namespace sphstream::runtime::cpu
