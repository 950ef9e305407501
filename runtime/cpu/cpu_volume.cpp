// Volume modes on the CPU (cpu_volume.h).
#include "runtime/cpu/cpu_volume.h"

#include <tbb/parallel_for.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "runtime/core/brick_grid.h"
#include "runtime/core/compositing.h"
#include "runtime/core/grid_samples.h"
#include "runtime/core/stage_timer.h"
#include "runtime/core/transfer_function.h"
#include "runtime/cpu/cpu_bricks.h"
#include "runtime/cpu/ray_packet.h"

namespace sphstream::runtime::cpu {

Image render_volume(const Frame& frame, RenderStats& st) {
  if (frame.settings.grid != GridKind::Adaptive)
    throw std::invalid_argument(
        "the cpu backend renders dvr, iso and mixed on the adaptive grid only; use --grid "
        "adaptive (the default), or --backend gl or reference for --grid full");
  auto t0 = Clock::now();
  const RenderSettings& s = frame.settings;
  const ViewParticles& p = frame.particles;
  const bool normalize = s.field.normalize;
  if (normalize && p.w.size() != p.size())
    throw std::invalid_argument("cpu renderer: normalising needs the particles' weights w");
  const bool coverage = s.coverage && p.w.size() == p.size();
  const PerspectiveGrid grid(frame.view, frame.depth.z_near, frame.depth.z_far, 0, 0,
                             frame.depth.z_uniform);
  const std::vector<double> h = widened_smoothing(p, grid.kappa(), s.min_h_cells);
  const BrickGrid bg(grid, p, h, s.slab_slices, brick_grid_options(s));
  const BrickParticles particles(p, h, grid, s.kernel, normalize || coverage);
  const Classifier tf(s);
  Image image(grid.columns(), grid.rows(), 4);  // the rays' state (TileMarcher::march)
  CpuSlab slab(bg, particles);
  const TileMarcher march(bg, slab, s, tf, p.clip, normalize, coverage);
  st.stage_seconds["setup"] = seconds_since(t0);

  std::atomic<std::uint64_t> samples{0};
  double resample_s = 0.0, raycast_s = 0.0;
  int processed = 0;
  for (int sl = 0; sl < bg.slabs(); ++sl) {
    t0 = Clock::now();
    slab.build(sl);
    resample_s += seconds_since(t0);
    t0 = Clock::now();
    std::atomic<bool> active{false};
    tbb::parallel_for(0, bg.tile_count(), [&](int t) {
      bool live = false;
      samples += march.march(t % bg.tiles_x(), t / bg.tiles_x(), image, live);
      if (live) active = true;
    });
    raycast_s += seconds_since(t0);
    ++processed;
    if (!active) break;
  }
  describe_adaptive_frame(bg, resample_s, raycast_s, processed, samples, st);
  return image;
}

}  // namespace sphstream::runtime::cpu
