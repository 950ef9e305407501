// ColumnLodError and the frame estimate (column_lod_error.h).
#include "runtime/core/column_lod_error.h"

#include <cmath>
#include <numbers>

#include "runtime/core/line_integral.h"
#include "runtime/core/renderer.h"

namespace sphstream::runtime {
namespace {

// ε(s), rel. L2 of an isolated footprint with s level pixels per support radius on level 1
// against the same footprint at full resolution: bench/column_lod_eps.py (256², 6 random
// sub-pixel offsets each, rms), cpu renderer.
constexpr int kMeasured = 12;
constexpr std::array<double, kMeasured> kS = {1.0, 1.5, 2.0, 2.5, 3.0,  3.5,
                                              4.0, 5.0, 6.0, 8.0, 12.0, 16.0};
constexpr std::array<double, kMeasured> kEpsM4 = {7.264e-1, 3.746e-1, 1.736e-1, 7.873e-2,
                                                  3.180e-2, 1.334e-2, 6.229e-3, 1.943e-3,
                                                  9.341e-4, 2.911e-4, 5.392e-5, 1.604e-5};
constexpr std::array<double, kMeasured> kEpsWendland2 = {7.658e-1, 4.290e-1, 2.185e-1,  1.121e-1,
                                                         5.577e-2, 2.217e-2, 1.198e-2,  3.911e-3,
                                                         1.591e-3, 3.664e-4, 4.946e-05, 1.325e-5};

// ε(s) interpolated in log-log between the measured points, flat outside them: below s = 1 a
// footprint is hardly sampled at all (ε ~ 1), above 16 the levels are not used in practice.
double eps_at(const std::array<double, kMeasured>& eps, double s) {
  const auto& s_at = kS;
  if (s <= s_at.front()) return eps.front();
  if (s >= s_at.back()) return eps.back();
  std::size_t i = 0;
  while (s_at[i + 1] < s) ++i;
  const double t = std::log(s / s_at[i]) / std::log(s_at[i + 1] / s_at[i]);
  return std::exp(std::log(eps[i]) + t * std::log(eps[i + 1] / eps[i]));
}

}  // namespace

ColumnLodError::ColumnLodError(KernelType kernel, double r_max_px) {
  const bool wendland = kernel == KernelType::WendlandC2;
  const auto& eps = wendland ? kEpsWendland2 : kEpsM4;
  const double r_max = r_max_px > 0.0 ? r_max_px : 1.0;
  inv_step_ = double(kSamples - 1) / r_max;
  for (int k = 0; k < kSamples; ++k) {
    const double s = r_max * k / (kSamples - 1);
    const double e = eps_at(eps, s);
    eps2_[k] = e * e;
  }
}

double column_profile_f2(KernelType kernel) {
  // F2 = ∫_0^2 f(b)² 2π b db by the trapezoidal rule over the table's samples b_i = 2i/(n − 1),
  // once per kernel.
  static const std::array<double, 2> f2 = [] {
    std::array<double, 2> out{};
    for (const KernelType k : {KernelType::CubicSplineM4, KernelType::WendlandC2}) {
      const std::vector<float>& f = LineIntegralTable::get(k).full_samples();
      const double db = 2.0 / double(f.size() - 1);
      double sum = 0.0;
      for (std::size_t i = 0; i < f.size(); ++i) {
        const double b = db * double(i), v = double(f[i]) * f[i] * b;
        sum += (i == 0 || i + 1 == f.size()) ? 0.5 * v : v;
      }
      out[int(k)] = 2.0 * std::numbers::pi * sum * db;
    }
    return out;
  }();
  return f2[int(kernel)];
}

double column_lod_error_estimate(double weight, const Frame& frame, const Image& image) {
  if (!(weight > 0.0)) return 0.0;
  double norm2 = 0.0;
  for (const float v : image.pixels) norm2 += double(v) * v;
  if (!(norm2 > 0.0)) return 0.0;
  const double kappa = frame.view.pixel_angle();
  return std::sqrt(weight * column_profile_f2(frame.settings.kernel) / (kappa * kappa) / norm2);
}

}  // namespace sphstream::runtime
