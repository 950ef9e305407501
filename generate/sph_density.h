// Smoothing lengths from the k nearest neighbours and SPH summation densities, for generated
// particle sets (and for tests that build fixtures from their own positions).
//
// Convention (DESIGN.md, support 2h): the kernel support 2h_i is the distance from particle i to
// its k-th nearest particle, counting i itself as the first (so k - 1 others lie within 2h_i,
// the k-th on its boundary where W = 0). The density is the SPH sum including the
// self-contribution,  rho_i = sum_j m_j W(|x_i - x_j|, h_i),  which only needs the k neighbours.
//
// Known bias for randomly (Poisson) sampled positions: with the self term, E[rho_i] is
//   rho (1 + w(0) (32 pi / 3) / (k - 2))   (M4: 1 + (32/3)/(k - 2) = 1.172 at k = 64),
// see poisson_knn_density_bias(). Glass-like (relaxed) particle sets do not have it; field
// estimates at points that are not particles (sum_j m_j W(x - x_j, h_j)) are unbiased.
#pragma once

#include "formats/particle_batch.h"
#include "runtime/core/kernel.h"

namespace sphstream::gen {

// Fills batch.h and batch.density from batch.x/y/z and batch.mass (TBB-parallel kd-tree kNN,
// positions taken relative to the bounding-box centre so a scene offset by 1e9 keeps its
// precision). Needs 2 <= k <= batch.size(); throws std::invalid_argument otherwise, and
// formats::InputError when a particle has k - 1 coincident neighbours (h would be 0).
void compute_knn_h_and_density(formats::ParticleBatch& batch, int k,
                               runtime::KernelType kernel = runtime::KernelType::CubicSplineM4);

// The expected ratio of the summed density above to the true density for Poisson-sampled
// particles, to leading order in the smoothing (derivation: given 2h = distance to the
// (k-1)-th other point, the k-2 nearer ones are uniform in that ball, contributing
// (k-2) m / V(2h) on average; the self term m w(0)/h^3 equals w(0) (32 pi/3) m / V(2h); and
// E[1/V] = n / (k-2) for the volume to the (k-1)-th point of a Poisson process of density n).
double poisson_knn_density_bias(int k, runtime::KernelType kernel);

}  // namespace sphstream::gen
