// LOD merge: the representative particles of an inner node, one per occupied cell of a G³ grid
// over the node, merged from the children's particles (originals or representatives) so that per
// representative r of the particles i merged into it (DESIGN.md, Level of detail):
//   m_r   = Σ m_i                                   (mass)
//   x_r   = Σ m_i x_i / m_r                         (centre of mass)
//   m_r/ρ_r = Σ m_i/ρ_i                             (volume; when the input has density)
//   a_r   = Σ m_i a_i / m_r                         (every other attribute)
//   c_W h_r² = Σ m_i (|x_i − x_r|² + c_W h_i²) / m_r (kernel second moment)
// and the spread S_r = Σ (S_i + m_i |x_i − x_r|²) (S = 0 for originals), which is Σ over the
// ORIGINAL particles o under r of m_o |x_o − x_r|² (parallel-axis theorem, by induction).
//
// Error measure of a node against its subtree: the displacement
//   D = sqrt(Σ_r S_r / M),
// the mass-weighted RMS distance of the subtree's original particles from the representative
// they were merged into. Mass, centre of mass and the second moment Σ m (|x − c|² + c_W h²) about
// any centre c are conserved exactly (to rounding); D measures what the merge moves, and
// D ≤ sqrt(c_W) · scale by construction (S_r ≤ m_r c_W h_r²).
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "formats/particle_batch.h"

namespace sphstream::preprocess {

// c_W = ∫ W r² dV / h² for the kernels of runtime/core/kernel.h (M4 9/10, Wendland C2 4/5).
// Duplicated here because preprocess must not include runtime/; a test checks they agree.
double kernel_variance_of(const std::string& kernel);  // "m4" | "wendland2"; throws otherwise

struct NodeParticles {
  formats::ParticleBatch p;
  std::vector<double> spread;  // S per particle (see above); 0 for originals
  std::size_t size() const { return p.size(); }
};

struct MergeConfig {
  int grid = 16;                 // G: at most G³ representatives per node
  double kernel_variance = 0.9;  // c_W
};

// Representatives of the cell with lower corner `lo` and side `side` from its children's
// particles, taken in the given order (which fixes the floating-point sums: deterministic).
// Output is ordered by grid cell index (x fastest).
NodeParticles merge_representatives(const std::vector<const NodeParticles*>& children,
                                    const std::array<double, 3>& lo, double side,
                                    const MergeConfig& config);

// Σ_r S_r / M of a node's particles, square-rooted: the displacement D above.
double displacement(const NodeParticles& node);

}  // namespace sphstream::preprocess
