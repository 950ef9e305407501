// GridSamples: the resampled field at the vertices of slices [k0, k1) of a PerspectiveGrid, in
// double, laid out [k − k0][j][i] (i fastest). Both renderers can produce it, which is how the
// tests compare the GL resampling against the CPU reference at the same discretisation.
//   numerator   Σ q_j W(|x_v − x_j|, h_eff,j)
//   denominator Σ w_j W(|x_v − x_j|, h_eff,j)   (empty unless normalising)
// with h_eff the widened smoothing length (view_particles.h, κ of the grid, z of the particle).
#pragma once

#include <cstddef>
#include <vector>

namespace sphstream::runtime {

// The field from its sums: num/den when normalising (0 where den = 0), else num.
inline double field_value(double num, double den, bool normalize) {
  if (!normalize) return num;
  return den > 0.0 ? num / den : 0.0;
}

struct GridSamples {
  int k0 = 0, k1 = 0, columns = 0, rows = 0;
  std::vector<double> numerator, denominator;
  std::size_t index(int i, int j, int k) const {
    return (std::size_t(k - k0) * rows + j) * columns + i;
  }
};

}  // namespace sphstream::runtime
