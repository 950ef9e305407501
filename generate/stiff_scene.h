// The stiff scene: two Plummer clusters whose smoothing lengths differ by ~10^3, the whole scene
// offset far from the origin, to stress precision and level of detail in the renderers.
//
// Parameters (defaults): the wide cluster has scale a = 1, mass M = 1 and the first n/2
// particles; the dense cluster has scale ratio·a (5e-4), mass mass_ratio·M (1e-2) and the other
// n - n/2 particles, centred 2a from the wide one along +x (where the wide density is 1/56 of
// its central value). Equal particle counts at a scale ratio of 5e-4 put the median smoothing
// lengths ~2·10^3 apart (h scales with a · (k/N)^(1/3)); the dense cluster's column density peak
// is 4·10^4 times the wide one's. Both clusters are sampled as in plummer.h (truncated at 50 of
// their own scale radii); h and density come from kNN over the combined set, computed on the
// final (offset) positions, so they are consistent with exactly the doubles that are stored.
// Everything is shifted by offset + center in every coordinate (offset 1e9: positions there
// have a resolution of 1.2e-7, ~0.5% of the dense cluster's central h at n = 1e5; stored as
// double they keep it, float32 would round them to 64).
#pragma once

#include <array>
#include <cstdint>

#include "formats/particle_batch.h"
#include "runtime/core/kernel.h"

namespace sphstream::gen {

struct StiffOptions {
  std::uint64_t n = 100000;  // both clusters together
  std::uint64_t seed = 1;
  double scale = 1.0;                     // a of the wide cluster
  double mass = 1.0;                      // M of the wide cluster
  double scale_ratio = 5e-4;              // dense scale / wide scale
  double mass_ratio = 1e-2;               // dense mass / wide mass
  double offset = 1e9;                    // added to every coordinate
  std::array<double, 3> center{0, 0, 0};  // added too: the wide cluster's centre is offset+center
  int neighbours = 64;
  runtime::KernelType kernel = runtime::KernelType::CubicSplineM4;
};

struct StiffScene {
  formats::ParticleBatch batch;  // particles [0, wide_count) wide, the rest dense
  std::uint64_t wide_count = 0;
  std::array<double, 3> wide_center{}, dense_center{};
  double wide_scale = 0, dense_scale = 0, wide_mass = 0, dense_mass = 0;
};

StiffScene make_stiff(const StiffOptions& options);

}  // namespace sphstream::gen
