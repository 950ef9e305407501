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

formats::ParticleBatch make_plummer(const PlummerOptions& o) {
  if (o.n == 0) throw std::invalid_argument("plummer: n must be > 0");
  if (!(o.scale > 0.0) || !(o.mass > 0.0) || !std::isfinite(o.scale) || !std::isfinite(o.mass))
    throw std::invalid_argument("plummer: scale and mass must be positive and finite");
  const std::size_t n = o.n;
  const double ft = plummer_truncated_fraction(o.truncation);
  const double m = o.mass / static_cast<double>(n);
  const CounterRng rng(o.seed, o.stream);
  formats::ParticleBatch b;
  b.x.resize(n);
  b.y.resize(n);
  b.z.resize(n);
  b.mass.assign(n, m);
  auto& u = b.fields["InternalEnergy"];
  u.resize(n);
  tbb::parallel_for(std::size_t{0}, n, [&](std::size_t i) {
    const double X = ft * rng.uniform(3 * i);  // enclosed-mass fraction, in (0, f_t)
    const double r = o.scale / std::sqrt(std::pow(X, -2.0 / 3.0) - 1.0);
    const double cos_t = 2.0 * rng.uniform(3 * i + 1) - 1.0;
    const double phi = 2.0 * std::numbers::pi * rng.uniform(3 * i + 2);
    const double sin_t = std::sqrt(std::max(0.0, 1.0 - cos_t * cos_t));
    b.x[i] = o.center[0] + r * sin_t * std::cos(phi);
    b.y[i] = o.center[1] + r * sin_t * std::sin(phi);
    b.z[i] = o.center[2] + r * cos_t;
    u[i] = plummer_internal_energy(o.mass, o.scale, r);
  });
  if (o.compute_sph) compute_knn_h_and_density(b, o.neighbours, o.kernel);
  return b;
}

}  // namespace sphstream::gen
