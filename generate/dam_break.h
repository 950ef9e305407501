// The dam-break scene: a column of water at rest in the corner of a tank, the initial state of
// the classic dam-break test, with a signed hydrostatic pressure field for rendering signed data.
//
// Geometry (SI units: m, kg, Pa; y is up, gravity along -y): particles sit on a cubic lattice of
// spacing dx at the cell centres (i + 1/2) dx, i = 0 … nx-1 (likewise ny along y, nz along z),
// so they fill the box [0, nx dx] x [0, ny dx] x [0, nz dx] exactly, each particle standing for
// one dx^3 of water. The requested width W, depth D and height H (default 1 : 0.5 : 2) set the
// aspect ratio: nx is chosen so that nx · lround(nx D/W) · lround(nx H/W) is closest to n, then
// dx = W / nx; the filled depth nz dx and height ny dx are within dx/2 of D and H and are the
// ones used below (DamBreakScene reports them). The column stands in the corner x = y = z = 0 of
// a tank 4W wide (x) and as deep as the column (z); the tank is not made of particles, so the
// top and the side towards +x are free surfaces, and at the walls and the floor the summed
// density drops just as it does there (no ghost particles).
//
// Per particle: mass m = rho0 dx^3 (total = rho0 · filled volume exactly), h = h_factor · dx
// (1.3 dx: kernel support 2h = 2.6 dx, DESIGN.md; the writers store GADGET's SmoothingLength
// = 2h), Density the SPH summation  rho_i = sum_j m W(|x_i - x_j|, h)  over the lattice (self
// included; M4 gives 0.9973 rho0 in the interior, Wendland C2 1.0095 rho0, about 0.77 rho0 on a
// face, 0.59 on an edge, 0.45 at a corner), and "Pressure" the hydrostatic
//   p = rho0 g (H - y) - p_offset,   p_offset = pressure_offset · rho0 g H,
// H the filled height, y the particle's own (jittered) height: with the default offset of half
// the bottom pressure, p is negative in the top half, positive below, so it tests DVR of signed
// fields. Velocities are zero (the writers store zeros); IDs are the writers' 1-based ones.
// Particle order: x fastest, then z, then y (horizontal layers from the floor up).
// Jitter: each coordinate moves by a uniform offset in (-jitter, jitter) · dx from
// CounterRng(seed, stream 0), so the same seed gives the same particles; jitter 0 is the exact
// lattice.
#pragma once

#include <array>
#include <cstdint>

#include "formats/particle_batch.h"
#include "runtime/core/kernel.h"

namespace sphstream::gen {

struct DamBreakOptions {
  std::uint64_t n = 25000;  // about this many particles (the lattice count closest to it)
  std::uint64_t seed = 1;
  double width = 1.0;   // W, along x
  double depth = 0.5;   // D, along z
  double height = 2.0;  // H, along y
  double rho0 = 1000.0;
  double gravity = 9.81;
  double h_factor = 1.3;         // h in units of dx
  double jitter = 1e-3;          // in units of dx, at most 0.1
  double pressure_offset = 0.5;  // p_offset in units of the bottom pressure rho0 g H
  runtime::KernelType kernel = runtime::KernelType::CubicSplineM4;
};

struct DamBreakScene {
  formats::ParticleBatch batch;
  std::array<std::int64_t, 3> lattice{};  // nx, ny, nz
  double dx = 0, h = 0, mass = 0;
  double width = 0, height = 0, depth = 0;  // the filled box: nx dx, ny dx, nz dx
  double p_offset = 0;                      // Pa
};

// nx, ny, nz for these options (as make_dam_break() chooses them).
std::array<std::int64_t, 3> dam_break_lattice(const DamBreakOptions& options);

// Throws std::invalid_argument on non-positive sizes, densities or h_factor, or jitter > 0.1.
DamBreakScene make_dam_break(const DamBreakOptions& options);

}  // namespace sphstream::gen
