// fit_depth_range over any source of view particles read by chunks() and load_block()
// (world_particles.h): ViewParticles and WorldParticles share it. Private to runtime/core.
#pragma once

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

#include "runtime/core/view_particles.h"
#include "runtime/core/world_particles.h"

namespace sphstream::runtime::detail {

// Minima and maxima are exact in any order, so the figures do not depend on the chunking.
template <class Source>
DepthRange fit_depth_range_of(const Source& src, double near_floor_ratio, double kappa,
                              double min_h_cells, bool uniform_slices,
                              std::size_t* in_view = nullptr) {
  DepthRange range;
  const std::vector<ParticleChunk> chunks = src.chunks(std::size_t(1) << 16);
  // The nearest support front, the farthest back, and the near plane: each particle's own front,
  // floored at near_floor_ratio of its own back. (Floored at the ratio of the overall far, one
  // smoothing length of 1e8 among particles of 0.1 put the near plane at 200 and clipped all the
  // others away.)
  struct Extent {
    double front, back, near;
    std::size_t kept;
  };
  const double inf = std::numeric_limits<double>::infinity();
  const Extent mm = tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, chunks.size(), 1), Extent{inf, -inf, inf, 0},
      [&](const auto& r, Extent acc) {
        ViewBlock b;
        for (std::size_t c = r.begin(); c != r.end(); ++c)
          for (std::size_t i = chunks[c].begin; i < chunks[c].end; i += kViewBlock) {
            src.load_block(chunks[c], i, b);
            for (std::size_t k = 0; k < b.n; ++k) {
              if (!b.in[k]) continue;
              const double h = widened_h(b.h[k], b.z[k], kappa, min_h_cells);
              const double front = b.z[k] - 2.0 * h, back = b.z[k] + 2.0 * h;
              acc.front = std::min(acc.front, front);
              acc.back = std::max(acc.back, back);
              acc.near = std::min(acc.near, std::max(front, back * near_floor_ratio));
              ++acc.kept;
            }
          }
        return acc;
      },
      [](Extent a, Extent b) {
        return Extent{std::min(a.front, b.front), std::max(a.back, b.back),
                      std::min(a.near, b.near), a.kept + b.kept};
      });
  if (in_view) *in_view = mm.kept;
  if (mm.kept == 0) return range;
  range.z_far = mm.back;
  range.z_near = mm.near;
  range.empty = !(range.z_far > 0.0);
  if (uniform_slices && kappa > 0.0 && !range.empty && mm.front <= 0.0) {
    // Smallest h of the supports reaching in front of z_c, for a shrinking z_c.
    auto h_min_before = [&](double z_c) {
      return tbb::parallel_reduce(
          tbb::blocked_range<std::size_t>(0, chunks.size(), 1), inf,
          [&](const auto& r, double acc) {
            ViewBlock b;
            for (std::size_t c = r.begin(); c != r.end(); ++c)
              for (std::size_t i = chunks[c].begin; i < chunks[c].end; i += kViewBlock) {
                src.load_block(chunks[c], i, b);
                for (std::size_t k = 0; k < b.n; ++k)
                  if (b.in[k] && b.z[k] - 2.0 * b.h[k] < z_c) acc = std::min(acc, b.h[k]);
              }
            return acc;
          },
          [](double a, double b) { return std::min(a, b); });
    };
    const double z_c = uniform_slices_end(range.z_far, kappa, h_min_before);
    if (z_c > range.z_near) range.z_uniform = z_c;
  }
  return range;
}

}  // namespace sphstream::runtime::detail
