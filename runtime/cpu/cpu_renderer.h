// CpuRenderer: the production renderer for machines without a GPU (runtime::Renderer), in float
// and with the GL renderer's levels of detail, spread over TBB threads.
//
//   column          — cpu_column.h: the 2D level of detail of column_splats.h, each level's
//                     image in screen tiles, then the levels upsampled into the final image.
//   dvr, iso, mixed — cpu_volume.h: the data-adaptive grid (brick_grid.h) resampled per slab
//                     in float brick by brick (cpu_bricks.h), rays marched per screen tile;
//                     the adaptive grid only (render() refuses --grid full).
//
// Unlike the reference (runtime/reference, double, exact) it approximates as GL does, so the two
// agree to float precision at equal settings (tests/cpu).
#pragma once

#include "runtime/core/renderer.h"

namespace sphstream::runtime::cpu {

class CpuRenderer : public Renderer {
 public:
  RenderResult render(const Frame& frame) override;
  // The column mode prepares its splats from the batches themselves (world_particles.h).
  bool reads_world(const RenderSettings& s) const override { return s.mode == RenderMode::Column; }
};

}  // namespace sphstream::runtime::cpu
