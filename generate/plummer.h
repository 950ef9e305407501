// Plummer sphere: the generator's reference scene with closed-form answers.
//
//   density         rho(r)   = 3M / (4 pi a^3) (1 + r^2/a^2)^(-5/2)
//   enclosed mass   M(r)     = M r^3 / (r^2 + a^2)^(3/2)
//   column density  Sigma(R) = M a^2 / (pi (a^2 + R^2)^2)
//   InternalEnergy  u(r)     = M / (4 sqrt(r^2 + a^2))   (G = 1, gamma = 5/3: the gas sphere in
//                    hydrostatic equilibrium, P = rho sigma^2 with the Plummer dispersion
//                    sigma^2 = M / (6 sqrt(r^2 + a^2)), u = 1.5 sigma^2)
//
// Sampling and truncation: each particle draws its enclosed-mass fraction X uniformly in
// (0, f_t) and takes r = a / sqrt(X^(-2/3) - 1), direction uniform on the sphere, with
// f_t = M(r_t)/M the mass fraction inside the truncation radius r_t (default 50a: f_t =
// (2500/2501)^1.5, 6.0e-4 of the analytic mass lies outside and is not sampled). Particles have
// equal masses M/N, so the total is exactly M and inside r_t the sampled density is the analytic
// one times 1/f_t (+0.06% at 50a). r_t <= 0 disables truncation (f_t = 1).
// Random numbers come from CounterRng(seed, stream 0): the same seed gives the same particles
// on any thread count. Velocities are not written (the writers store zeros).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "formats/particle_batch.h"
#include "runtime/core/kernel.h"

namespace sphstream::gen {

struct PlummerOptions {
  std::uint64_t n = 100000;
  std::uint64_t seed = 1;
  double scale = 1.0;  // a
  double mass = 1.0;   // M, the total over all particles
  std::array<double, 3> center{0, 0, 0};
  double truncation = 50.0;  // r_t in units of a; <= 0: none
  int neighbours = 64;       // k for the smoothing lengths (see sph_density.h)
  runtime::KernelType kernel = runtime::KernelType::CubicSplineM4;
  bool compute_sph = true;   // fill h and density (false: positions, masses only)
  std::uint64_t stream = 0;  // CounterRng stream, so scenes can combine spheres
};

// Positions, masses (M/N), InternalEnergy in fields, and (compute_sph) h and density.
formats::ParticleBatch make_plummer(const PlummerOptions& options);

// Particles [first, first + count) of the n = options.n that make_plummer(options) samples,
// bit-identical to those indices of its output (counter RNG): positions, masses M/N and
// InternalEnergy, no h or density. Memory is O(count), so any n can be produced in pieces.
formats::ParticleBatch sample_plummer_range(const PlummerOptions& options, std::uint64_t first,
                                            std::size_t count);

// Smoothing lengths and densities without a neighbour search, for samples too large to hold:
// h and density from the analytic profile at each particle's radius instead of from its sampled
// neighbours. The sampled number density inside r_t is n(r) = rho(r) / (f_t m), and for a
// Poisson process the ball reaching the (k-1)-th other particle (the kNN support 2h of
// sph_density.h) has mean volume (k - 1) / n(r), so
//   2h(r) = (3 (k - 1) f_t m / (4 pi rho(r)))^(1/3),   density = rho(r) / f_t,
// i.e. the kNN h up to its sampling scatter (about 4% at k = 64) and the true sampled density
// (unlike the kNN sum, without the self-contribution bias poisson_knn_density_bias()).
void fill_analytic_h_and_density(formats::ParticleBatch& batch, const PlummerOptions& options);
double plummer_analytic_h(const PlummerOptions& options, double r);

double plummer_density(double mass, double scale, double r);
double plummer_enclosed_mass(double mass, double scale, double r);
double plummer_column_density(double mass, double scale, double R);
double plummer_internal_energy(double mass, double scale, double r);
// f_t: the analytic mass fraction inside `truncation` (in units of a); 1 when truncation <= 0.
double plummer_truncated_fraction(double truncation);

}  // namespace sphstream::gen
