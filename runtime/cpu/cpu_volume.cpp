// Volume modes on the CPU (cpu_volume.h).
#include "runtime/cpu/cpu_volume.h"

#include <tbb/parallel_for.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "runtime/core/brick_grid.h"
#include "runtime/core/brick_march.h"
#include "runtime/core/compositing.h"
#include "runtime/core/grid_samples.h"
#include "runtime/core/transfer_function.h"
#include "runtime/cpu/cpu_bricks.h"

namespace sphstream::runtime::cpu {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

struct March {
  const BrickGrid& bg;
  const CpuSlab& slab;
  const RenderSettings& s;
  const Classifier& tf;
  const ClipBox& clip;
  bool normalize, coverage;

  // Ray (i, j) through its brick v of the slab (brick_march.h); returns the samples taken.
  std::uint64_t ray(const CpuSlab::View& v, int tx, int ty, int i, int j, RayState& ray,
                    std::vector<IsoCrossing>& crossings) const {
    const PerspectiveGrid& g = bg.grid();
    const int st = 1 << v.level, k0 = slab.k0();
    int a, b;
    double fa, fb;
    lattice_coordinate(i, BrickGrid::kTile * tx, st, v.cells, a, fa);
    lattice_coordinate(j, BrickGrid::kTile * ty, st, v.cells, b, fb);
    // The ray's bilinear weights in its lattice column, the same for every slice.
    const std::size_t o = b * v.row + a;
    const double w00 = (1 - fa) * (1 - fb), w10 = fa * (1 - fb), w01 = (1 - fa) * fb, w11 = fa * fb;
    auto bilinear = [&](const float* f) {
      return w00 * f[0] + w10 * f[1] + w01 * f[v.row] + w11 * f[v.row + 1];
    };
    // The field and the coverage (1 without RenderSettings::coverage) at lattice slice m.
    auto sample = [&](int m, double& cov) {
      cov = coverage ? 0.0 : 1.0;
      if (clip.enabled && !clip.contains(g.vertex(i, j, k0 + m * v.depth_step))) return 0.0;
      const std::size_t at = m * v.slice + o;
      const double num = bilinear(v.num + at), den = v.den ? bilinear(v.den + at) : 0.0;
      if (coverage) cov = den;
      return field_value(num, den, normalize);
    };
    auto field_at = [&](double x, double y, double k) {
      float num, den;
      slab.sums_at(x, y, k, num, den);
      return field_value(num, den, normalize);
    };
    return march_brick_ray(ray, s, tf, coverage, bg, i, j, k0, v.level, crossings, sample, field_at,
                           [&](int k) { return slab.depth(k - k0); });
  }
};

}  // namespace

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
  std::vector<RayState> rays(std::size_t(grid.columns()) * grid.rows());
  st.stage_seconds["setup"] = seconds_since(t0);

  CpuSlab slab(bg, particles);
  const March march{bg, slab, s, tf, p.clip, normalize, coverage};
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
      const int tx = t % bg.tiles_x(), ty = t / bg.tiles_x();
      const CpuSlab::View v = slab.brick(tx, ty);
      constexpr int kTile = BrickGrid::kTile;
      const int i1 = std::min(kTile * (tx + 1), grid.columns());
      const int j1 = std::min(kTile * (ty + 1), grid.rows());
      std::vector<IsoCrossing> crossings;
      std::uint64_t local = 0;
      bool any = false;
      for (int j = kTile * ty; j < j1; ++j)
        for (int i = kTile * tx; i < i1; ++i) {
          RayState& ray = rays[std::size_t(j) * grid.columns() + i];
          if (ray.transmittance < s.min_transmittance) continue;
          if (v.level != BrickGrid::kEmpty) local += march.ray(v, tx, ty, i, j, ray, crossings);
          any = any || ray.transmittance >= s.min_transmittance;
        }
      samples += local;
      if (any) active = true;
    });
    raycast_s += seconds_since(t0);
    ++processed;
    if (!active) break;
  }
  Image image(grid.columns(), grid.rows(), 4);
  for (int j = 0; j < grid.rows(); ++j)
    for (int i = 0; i < grid.columns(); ++i) {
      const RayState& ray = rays[std::size_t(j) * grid.columns() + i];
      image.at(i, j, 0) = float(ray.r);
      image.at(i, j, 1) = float(ray.g);
      image.at(i, j, 2) = float(ray.b);
      image.at(i, j, 3) = float(1.0 - ray.transmittance);
    }
  st.stage_seconds["resample"] = resample_s;
  st.stage_seconds["raycast"] = raycast_s;
  st.grid_columns = grid.columns();
  st.grid_rows = grid.rows();
  st.grid_slices = grid.slices();
  st.slabs_total = bg.slabs();
  st.slabs_processed = processed;
  st.slabs_skipped = bg.slabs() - processed;
  describe_brick_grid(bg, st);
  st.extra["samples_marched"] = std::uint64_t(samples);
  return image;
}

}  // namespace sphstream::runtime::cpu
