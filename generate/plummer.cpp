// Plummer sphere sampling (inverse-CDF radii, isotropic directions) and its analytic profiles.
#include "generate/plummer.h"

#include <oneapi/tbb/parallel_for.h>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "generate/counter_rng.h"
#include "generate/sph_density.h"

namespace sphstream::gen {

double plummer_density(double mass, double scale, double r) {
  const double s2 = (r * r) / (scale * scale);
  return 3.0 * mass / (4.0 * std::numbers::pi * scale * scale * scale) * std::pow(1.0 + s2, -2.5);
}

double plummer_enclosed_mass(double mass, double scale, double r) {
  return mass * r * r * r / std::pow(r * r + scale * scale, 1.5);
}

double plummer_column_density(double mass, double scale, double R) {
  const double t = scale * scale + R * R;
  return mass * scale * scale / (std::numbers::pi * t * t);
}

double plummer_internal_energy(double mass, double scale, double r) {
  return mass / (4.0 * std::sqrt(r * r + scale * scale));
}

double plummer_truncated_fraction(double truncation) {
  if (truncation <= 0.0) return 1.0;
  return plummer_enclosed_mass(1.0, 1.0, truncation);
}

namespace {

void check_options(const PlummerOptions& o) {
  if (o.n == 0) throw std::invalid_argument("plummer: n must be > 0");
  if (!(o.scale > 0.0) || !(o.mass > 0.0) || !std::isfinite(o.scale) || !std::isfinite(o.mass))
    throw std::invalid_argument("plummer: scale and mass must be positive and finite");
}

}  // namespace

formats::ParticleBatch sample_plummer_range(const PlummerOptions& o, std::uint64_t first,
                                            std::size_t count) {
  check_options(o);
  if (first > o.n || count > o.n - first)
    throw std::invalid_argument("plummer: range [" + std::to_string(first) + ", +" +
                                std::to_string(count) + ") outside the " + std::to_string(o.n) +
                                " particles");
  const double ft = plummer_truncated_fraction(o.truncation);
  const double m = o.mass / static_cast<double>(o.n);
  const CounterRng rng(o.seed, o.stream);
  formats::ParticleBatch b;
  b.x.resize(count);
  b.y.resize(count);
  b.z.resize(count);
  b.mass.assign(count, m);
  auto& u = b.fields["InternalEnergy"];
  u.resize(count);
  tbb::parallel_for(std::size_t{0}, count, [&](std::size_t j) {
    const std::uint64_t i = first + j;
    const double X = ft * rng.uniform(3 * i);  // enclosed-mass fraction, in (0, f_t)
    const double r = o.scale / std::sqrt(std::pow(X, -2.0 / 3.0) - 1.0);
    const double cos_t = 2.0 * rng.uniform(3 * i + 1) - 1.0;
    const double phi = 2.0 * std::numbers::pi * rng.uniform(3 * i + 2);
    const double sin_t = std::sqrt(std::max(0.0, 1.0 - cos_t * cos_t));
    b.x[j] = o.center[0] + r * sin_t * std::cos(phi);
    b.y[j] = o.center[1] + r * sin_t * std::sin(phi);
    b.z[j] = o.center[2] + r * cos_t;
    u[j] = plummer_internal_energy(o.mass, o.scale, r);
  });
  return b;
}

formats::ParticleBatch make_plummer(const PlummerOptions& o) {
  formats::ParticleBatch b = sample_plummer_range(o, 0, o.n);
  if (o.compute_sph) compute_knn_h_and_density(b, o.neighbours, o.kernel);
  return b;
}

double plummer_analytic_h(const PlummerOptions& o, double r) {
  const double ft = plummer_truncated_fraction(o.truncation);
  const double m = o.mass / static_cast<double>(o.n);
  const double rho = plummer_density(o.mass, o.scale, r);
  const double support =
      std::cbrt(3.0 * (o.neighbours - 1) * ft * m / (4.0 * std::numbers::pi * rho));
  return 0.5 * support;
}

void fill_analytic_h_and_density(formats::ParticleBatch& b, const PlummerOptions& o) {
  if (o.neighbours < 2) throw std::invalid_argument("plummer: neighbours must be >= 2");
  const double ft = plummer_truncated_fraction(o.truncation);
  const std::size_t n = b.size();
  b.h.resize(n);
  b.density.resize(n);
  tbb::parallel_for(std::size_t{0}, n, [&](std::size_t i) {
    const double r = std::hypot(b.x[i] - o.center[0], b.y[i] - o.center[1], b.z[i] - o.center[2]);
    b.h[i] = plummer_analytic_h(o, r);
    b.density[i] = plummer_density(o.mass, o.scale, r) / ft;
  });
}

}  // namespace sphstream::gen
