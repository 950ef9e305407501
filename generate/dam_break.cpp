// The dam-break column: lattice counts from n and the aspect ratio, jittered lattice positions,
// and the SPH density by a direct sum over lattice neighbours (no tree: a particle's neighbours
// are the ones a few lattice steps away).
#include "generate/dam_break.h"

#include <oneapi/tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>

#include "generate/counter_rng.h"

namespace sphstream::gen {

namespace {

void check_options(const DamBreakOptions& o) {
  auto positive = [](double v) { return v > 0.0 && std::isfinite(v); };
  if (o.n == 0) throw std::invalid_argument("dambreak: n must be > 0");
  if (!positive(o.width) || !positive(o.depth) || !positive(o.height))
    throw std::invalid_argument("dambreak: width, depth and height must be positive");
  if (!positive(o.rho0) || !positive(o.h_factor))
    throw std::invalid_argument("dambreak: rho0 and h_factor must be positive");
  if (!(o.gravity >= 0.0) || !std::isfinite(o.gravity) || !std::isfinite(o.pressure_offset))
    throw std::invalid_argument("dambreak: gravity must be >= 0 and the pressure offset finite");
  // Larger jitter would let particles beyond the neighbour stencil into the support.
  if (!(o.jitter >= 0.0) || o.jitter > 0.1)
    throw std::invalid_argument("dambreak: jitter must be in [0, 0.1] (units of dx)");
}

std::array<std::int64_t, 3> counts_for(std::int64_t nx, const DamBreakOptions& o) {
  // From the ratios, not from dx: D/W = 0.5 gives exactly 14.5 at nx = 29, rounded one way.
  auto along = [&](double extent) {
    return std::max<std::int64_t>(1, std::llround(static_cast<double>(nx) * extent / o.width));
  };
  return {nx, along(o.height), along(o.depth)};
}

}  // namespace

std::array<std::int64_t, 3> dam_break_lattice(const DamBreakOptions& o) {
  check_options(o);
  // n = nx · (nx H/W) · (nx D/W) before rounding; try the neighbours of that nx.
  const double est = std::cbrt(static_cast<double>(o.n) * o.width * o.width / (o.height * o.depth));
  const auto centre = static_cast<std::int64_t>(std::floor(est));
  std::array<std::int64_t, 3> best{};
  std::uint64_t best_miss = std::numeric_limits<std::uint64_t>::max();
  for (std::int64_t nx = std::max<std::int64_t>(1, centre - 1); nx <= centre + 2; ++nx) {
    const auto c = counts_for(nx, o);
    const auto count = static_cast<std::uint64_t>(c[0] * c[1] * c[2]);
    const std::uint64_t miss = count > o.n ? count - o.n : o.n - count;
    if (miss < best_miss) best = c, best_miss = miss;  // ties: the smaller lattice
  }
  return best;
}

DamBreakScene make_dam_break(const DamBreakOptions& o) {
  DamBreakScene s;
  s.lattice = dam_break_lattice(o);
  // Plain variables, not a structured binding: the lambdas below capture them, which clang
  // before 16 (the sanitizer build's clang-14) refuses for bindings.
  const std::int64_t nx = s.lattice[0], ny = s.lattice[1], nz = s.lattice[2];
  s.dx = o.width / static_cast<double>(nx);
  s.h = o.h_factor * s.dx;
  s.mass = o.rho0 * s.dx * s.dx * s.dx;
  s.width = static_cast<double>(nx) * s.dx;
  s.height = static_cast<double>(ny) * s.dx;
  s.depth = static_cast<double>(nz) * s.dx;
  s.p_offset = o.pressure_offset * o.rho0 * o.gravity * s.height;

  const auto n = static_cast<std::size_t>(nx * ny * nz);
  formats::ParticleBatch& b = s.batch;
  b.x.resize(n);
  b.y.resize(n);
  b.z.resize(n);
  b.h.assign(n, s.h);
  b.mass.assign(n, s.mass);
  b.density.resize(n);
  auto& p = b.fields["Pressure"];
  p.resize(n);
  const CounterRng rng(o.seed, 0);
  auto index = [&](std::int64_t i, std::int64_t j, std::int64_t k) {
    return static_cast<std::size_t>((j * nz + k) * nx + i);
  };
  tbb::parallel_for(std::int64_t{0}, ny, [&](std::int64_t j) {
    for (std::int64_t k = 0; k < nz; ++k) {
      for (std::int64_t i = 0; i < nx; ++i) {
        const std::size_t q = index(i, j, k);
        auto coord = [&](std::int64_t l, int axis) {
          const double u = o.jitter == 0.0 ? 0.5 : rng.uniform(3 * q + axis);
          return (static_cast<double>(l) + 0.5 + (2.0 * u - 1.0) * o.jitter) * s.dx;
        };
        b.x[q] = coord(i, 0);
        b.y[q] = coord(j, 1);
        b.z[q] = coord(k, 2);
        p[q] = o.rho0 * o.gravity * (s.height - b.y[q]) - s.p_offset;
      }
    }
  });

  // Lattice neighbours up to `reach` steps along each axis cover the support 2h even with the
  // jitter moving both particles towards each other.
  const auto reach = static_cast<std::int64_t>(std::floor(2.0 * o.h_factor + 2.0 * o.jitter));
  tbb::parallel_for(std::int64_t{0}, ny, [&](std::int64_t j) {
    for (std::int64_t k = 0; k < nz; ++k) {
      for (std::int64_t i = 0; i < nx; ++i) {
        const std::size_t q = index(i, j, k);
        double rho = 0.0;
        for (std::int64_t jj = std::max<std::int64_t>(0, j - reach);
             jj <= std::min(ny - 1, j + reach); ++jj)
          for (std::int64_t kk = std::max<std::int64_t>(0, k - reach);
               kk <= std::min(nz - 1, k + reach); ++kk)
            for (std::int64_t ii = std::max<std::int64_t>(0, i - reach);
                 ii <= std::min(nx - 1, i + reach); ++ii) {
              const std::size_t r = index(ii, jj, kk);
              const double d = std::hypot(b.x[r] - b.x[q], b.y[r] - b.y[q], b.z[r] - b.z[q]);
              rho += s.mass * runtime::kernel_W(o.kernel, d, s.h);
            }
        b.density[q] = rho;
      }
    }
  });
  return s;
}

}  // namespace sphstream::gen
