// max_opacity_length (opacity_length.h): two parallel passes, the particles' angular extent, then
// the opacity length per bin.
#include "runtime/core/opacity_length.h"

#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include "runtime/core/line_integral.h"
#include "runtime/core/transfer_function.h"

namespace sphstream::runtime {
namespace {

// Aim for this many particles per bin on average: the max over bins of a Poisson count is then
// biased by a few times 1/√256 ≈ 6% only; bins per axis at most kMaxBins.
constexpr double kParticlesPerBin = 256.0;
constexpr int kMaxBins = 64;

struct Extent {
  double u0 = std::numeric_limits<double>::infinity(), u1 = -u0, v0 = u0, v1 = -u0;
  std::size_t count = 0;
};

}  // namespace

double max_opacity_length(const ViewParticles& p, const RenderSettings& s) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (p.size() == 0 || p.w.size() != p.size()) return nan;
  // Extent of the particles wholly in front of the eye (those straddling it have unbounded x/z).
  const Extent e = tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, p.size()), Extent{},
      [&](const auto& r, Extent acc) {
        for (std::size_t n = r.begin(); n != r.end(); ++n) {
          if (!(p.z[n] > 2.0 * p.h[n])) continue;
          const double u = p.x[n] / p.z[n], v = p.y[n] / p.z[n];
          acc.u0 = std::min(acc.u0, u), acc.u1 = std::max(acc.u1, u);
          acc.v0 = std::min(acc.v0, v), acc.v1 = std::max(acc.v1, v);
          ++acc.count;
        }
        return acc;
      },
      [](Extent a, const Extent& b) {
        a.u0 = std::min(a.u0, b.u0), a.u1 = std::max(a.u1, b.u1);
        a.v0 = std::min(a.v0, b.v0), a.v1 = std::max(a.v1, b.v1);
        a.count += b.count;
        return a;
      });
  if (e.count == 0) return nan;
  const int bins = std::clamp(int(std::sqrt(double(e.count) / kParticlesPerBin)), 1, kMaxBins);
  const double du = (e.u1 - e.u0) / bins, dv = (e.v1 - e.v0) / bins;
  const std::vector<float> baked = TransferFunction::from_spec(s.tf).bake();
  const double f0 = LineIntegralTable::get(s.kernel).full(0.0);
  // Cloud-in-cell onto the bin centres: a particle's share goes to the four nearest centres
  // bilinearly (all of it to the nearest one beyond the outermost centres), so a regular lattice
  // is not aliased into alternating counts per bin, as nearest-bin counting would be.
  auto split = [&](double x, double x0, double dx, int& i, double& t) {
    const double f = dx > 0.0 ? (x - x0) / dx - 0.5 : 0.0;
    i = std::clamp(int(std::floor(f)), 0, bins - 1);
    t = std::clamp(f - i, 0.0, 1.0);
    if (f <= 0.0 || i == bins - 1) t = 0.0;
  };
  // Fixed chunks summed in order: the same absorption on every run (no thread-dependent rounding).
  const std::size_t chunk = std::max<std::size_t>(1 << 16, p.size() / 64 + 1);
  const std::size_t chunks = (p.size() + chunk - 1) / chunk;
  std::vector<std::vector<double>> partial(chunks);
  tbb::parallel_for(std::size_t{0}, chunks, [&](std::size_t c) {
    std::vector<double>& acc = partial[c];
    acc.assign(std::size_t(bins) * bins, 0.0);
    for (std::size_t n = c * chunk; n < std::min(p.size(), (c + 1) * chunk); ++n) {
      const double z = p.z[n], w = p.w[n];
      if (!(z > 0.0) || !(w > 0.0)) continue;
      const double u = p.x[n] / z, v = p.y[n] / z;
      if (u < e.u0 || u > e.u1 || v < e.v0 || v > e.v1) continue;
      const double alpha = sample_baked(baked, tf_coordinate(p.q[n] / w, s))[3];  // A = q/w
      if (!(alpha > 0.0)) continue;
      const double per_depth = std::sqrt(1.0 + u * u + v * v) / (du * dv * z * z);
      const double cap = f0 / (p.h[n] * p.h[n]);
      const double add = alpha * w * std::min(per_depth, cap);
      int i, j;
      double tu, tv;
      split(u, e.u0, du, i, tu);
      split(v, e.v0, dv, j, tv);
      const int i1 = std::min(i + 1, bins - 1), j1 = std::min(j + 1, bins - 1);
      acc[std::size_t(j) * bins + i] += add * (1.0 - tu) * (1.0 - tv);
      acc[std::size_t(j) * bins + i1] += add * tu * (1.0 - tv);
      acc[std::size_t(j1) * bins + i] += add * (1.0 - tu) * tv;
      acc[std::size_t(j1) * bins + i1] += add * tu * tv;
    }
  });
  std::vector<double> total(std::size_t(bins) * bins, 0.0);
  for (const std::vector<double>& a : partial)
    for (std::size_t b = 0; b < a.size(); ++b) total[b] += a[b];
  // The outermost bins straddle the edge of the extent, where the particles' discrete positions
  // put up to half a particle spacing more (or less) into them than their area holds (+6% per
  // edge on a lattice of 8 columns a bin): the maximum is taken over the inner bins.
  const int edge = bins >= 3 ? 1 : 0;
  double densest = 0.0;
  for (int j = edge; j < bins - edge; ++j)
    for (int i = edge; i < bins - edge; ++i)
      densest = std::max(densest, total[std::size_t(j) * bins + i]);
  return densest;
}

}  // namespace sphstream::runtime
