// An estimate of a column image's level-of-detail error (rel. L2 against the same frame rendered
// without the 2D levels, column_splats.h), made from the footprints as they are placed: what
// `--stats` reports as extra.lod_error_estimate, so that a frame says how accurate it is.
//
// Model: a particle splatted on level L >= 1 is sampled there with s level pixels per support
// radius (s ∈ (r_max/2, r_max] but where the level is clamped) and upsampled to the image. On
// its own, its image is then off by ε(s) of its footprint's L2 norm over the pixels,
// ‖fp‖² = q² F2 / (h² κ² d²) (column density q/h² f(b/h), F2 = ∫ f(β)² d²β, κ the pixel angle,
// d its distance). ε(s) was measured once per kernel on isolated footprints (rms over sub-pixel
// offsets, bench/column_lod_eps.py); it depends on s and hardly on L (L = 1 and L = 2 agree to
// 2 %). A footprint cut by the image's border takes the same ε(s): the coarse levels reach past
// the image (level_margin, column_splats.h), so the upsampling reads its values there too (when
// the levels were clamped at the edge, such footprints were off by 3-200 times as much).
// Overlapping particles' errors add with random phases, so the estimate is sqrt(Σ ε(s_i)² ‖fp_i‖²)
// / ‖image‖₂.
//
// Against the true error on bench/column_cpu.sh's Plummer spheres (1024², 10⁶ and 4·10⁶
// particles), the tables made from isolated footprints only: 0.91-1.03 of it for r_max = 4-16
// (8.11e-4 against 7.88e-4 at 4·10⁶, r_max = 5; 3.42e-6 against 3.32e-6 at 10⁶, r_max = 16).
#pragma once

#include <algorithm>
#include <array>

#include "runtime/core/image.h"
#include "runtime/core/kernel.h"

namespace sphstream::runtime {

struct Frame;

class ColumnLodError {
 public:
  ColumnLodError(KernelType kernel, double r_max_px);
  // ε(s)² for a footprint of s level pixels per support radius.
  double eps2(double s) const {
    const double x = s * inv_step_;
    const int i = x < double(kSamples - 1) ? int(x) : kSamples - 2;
    const double t = std::min(x - double(i), 1.0);
    return eps2_[i] + t * (eps2_[i + 1] - eps2_[i]);
  }

 private:
  static constexpr int kSamples = 257;  // over s ∈ [0, r_max]
  std::array<double, kSamples> eps2_{};
  double inv_step_ = 0.0;
};

// F2 of a kernel: ∫ f(β)² d²β of its normalised column profile (0.252 for M4, 0.285 for
// Wendland C2).
double column_profile_f2(KernelType kernel);

// The estimate for a frame whose coarse-level splats summed `weight` = Σ ε(s)² q²/(h² d²)
// (ColumnSplats::lod_error2) into `image`: 0 without coarse splats or without any image.
double column_lod_error_estimate(double weight, const Frame& frame, const Image& image);

}  // namespace sphstream::runtime
