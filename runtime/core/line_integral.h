// Line integrals of the kernels, for column density.
//
// With w(q) the dimensionless profile of kernel.h (support q < 2), a ray passing at distance R
// from a particle of smoothing length h sees
//     F(R, h) = ∫ W(√(R² + s²), h) ds = f(R/h) / h²,        f(b) = ∫ w(√(b² + t²)) dt,
// and the part of it up to a ray coordinate s (s = 0 at the closest approach):
//     F(R, h; s) = g(R/h, s/h) / h²,                         g(b, u) = ∫_{−∞}^{u} w(√(b²+t²)) dt.
// The tables are built once per kernel by adaptive Gauss–Legendre quadrature in double. `full`
// and `partial` evaluate them with cubic interpolation (error < 1e-9 of f(0)); the float samples
// are what the GL renderer uploads and interpolates linearly. The partial tables are built on
// their first use (most frames clip no support, and a command renders one frame): the double
// one for `partial` (the exact reference; half a million integrals, 80 ms of CPU) apart from
// the float samples (the GL and cpu renderers'), which are integrated directly at their own
// 256² nodes (a few ms): made from the double table, they had cost a 4·10⁶-particle column
// render 0.04 s of its 0.65 s whenever one support was clipped.
#pragma once

#include <mutex>
#include <vector>

#include "runtime/core/kernel.h"

namespace sphstream::runtime {

class LineIntegralTable {
 public:
  // Built on first use, thread-safe.
  static const LineIntegralTable& get(KernelType kernel);

  double full(double b) const;               // f(b); 0 for b >= 2
  double partial(double b, double u) const;  // g(b, u); 0 for u <= −2, f(b) for u >= 2

  // GPU layout. full_samples: f(b_i), b_i = 2 i/(full_size−1). partial_samples: row-major
  // [partial_rows][partial_cols], g(b_r, u_c) with b_r = 2 r/(rows−1), u_c = −2 + 4 c/(cols−1).
  static constexpr int kFullSize = 4096;
  static constexpr int kPartialRows = 256, kPartialCols = 256;
  const std::vector<float>& full_samples() const { return full_f_; }
  const std::vector<float>& partial_samples() const;

 private:
  explicit LineIntegralTable(KernelType kernel);
  void build_partial() const;
  void build_partial_samples() const;
  double partial_at_built(double b, double u) const;
  KernelType kernel_;
  std::vector<double> full_;  // fine table in double for full()
  std::vector<float> full_f_;
  // Built once, on first use (build_partial), by whichever thread asks first.
  mutable std::once_flag partial_built_;
  mutable std::vector<double> partial_;  // fine table in double for partial()
  mutable int partial_rows_ = 0, partial_cols_ = 0;
  mutable std::once_flag partial_samples_built_;
  mutable std::vector<float> partial_f_;
};

}  // namespace sphstream::runtime
