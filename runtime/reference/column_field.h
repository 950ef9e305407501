// ColumnField: the exact field along one perspective-grid column, the inner loop shared by the
// reference resampling and ray casting (reference_field.cpp, reference_raycast.cpp).
#pragma once

#include <cstdint>
#include <vector>

#include "runtime/core/grid_samples.h"
#include "runtime/core/kernel.h"
#include "runtime/core/perspective_grid.h"
#include "runtime/core/view_particles.h"
#include "runtime/reference/screen_bins.h"

namespace sphstream::runtime {

// One particle as the inner loop reads it (array of structures, for locality).
struct FieldParticle {
  double x, y, z;  // view space
  double h;        // widened
  double q, w;     // numerator and denominator weights (w = 0 without a denominator)
  int k_lo, k_hi;  // slices the support sphere's depth extent [z − 2h, z + 2h] may touch
};

class ColumnField {
 public:
  ColumnField(const ViewParticles& p, const std::vector<double>& h_eff, const PerspectiveGrid& grid,
              KernelType kernel, bool normalize, bool coverage = false);

  const PerspectiveGrid& grid;
  const std::vector<double> z;  // z[k] = grid.slice_depth(k), all slices
  const KernelType kernel;
  const bool normalize;  // the field is num/den
  const bool coverage;   // den is the coverage (RenderSettings::coverage)
  bool denominator() const { return normalize || coverage; }  // den is summed
  std::vector<FieldParticle> particles;

  // Adds Σ q W to num[k − k0] and (denominator()) Σ w W to den[k − k0] for k ∈ [k0, k1), over the
  // candidate particles [first, last); for each, only on the slices its support spans. Returns
  // the number of candidates whose support meets the column's ray.
  std::uint64_t accumulate(int i, int j, int k0, int k1, const std::uint32_t* first,
                           const std::uint32_t* last, double* num, double* den) const;

  // The two halves of accumulate, for callers that walk one column slab by slab: the candidates
  // whose support meets ray (i, j) with the slices it spans there, in candidate order...
  struct RayHit {
    std::uint32_t n;
    int k_lo, k_hi;  // inclusive
  };
  void gather(int i, int j, int k0, int k1, const std::uint32_t* first, const std::uint32_t* last,
              std::vector<RayHit>& hits) const;
  // ...and their sums over slices [k0, k1) into num[k − k0], den[k − k0].
  void sum(int i, int j, int k0, int k1, const RayHit* first, const RayHit* last, double* num,
           double* den) const;
};

// Support radii for ScreenBins: 2·h_eff, or −1 (not binned) for particles whose support's depth
// extent misses slices [k0, k1).
std::vector<double> slab_support_radii(const ColumnField& field, int k0, int k1);

// Support radii 2·h_eff (widened_smoothing: view_particles.h).
std::vector<double> support_radii(const std::vector<double>& h_eff);
ScreenRays grid_rays(const PerspectiveGrid& grid);

}  // namespace sphstream::runtime
