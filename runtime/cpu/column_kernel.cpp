// The octave polynomials of column_kernel.h.
#include "runtime/cpu/column_kernel.h"

#include <array>
#include <bit>
#include <cmath>
#include <numbers>
#include <utility>

namespace sphstream::runtime::cpu {
namespace {

constexpr int kN = OctaveFit::kDegree + 1;

// Segment seg's s range [lo, lo + width).
std::pair<double, double> segment(int seg) {
  if (seg == OctaveFit::kSegments - 1) return {0.0, 1.0 / 32.0};
  const double lo = std::ldexp(1.0, 1 - seg);
  return {lo, lo};
}

// The monomial coefficients of the polynomial of degree kN − 1 through (x_j, y_j): the Vandermonde
// system, solved by Gaussian elimination with partial pivoting in double (its condition number on
// [−1/2, 1/2] at degree 6 is about 1e4, far inside double's digits).
std::array<double, kN> interpolate(const std::array<double, kN>& x, std::array<double, kN> y) {
  std::array<std::array<double, kN>, kN> a{};
  for (int j = 0; j < kN; ++j)
    for (int k = 0; k < kN; ++k) a[j][k] = std::pow(x[j], k);
  for (int c = 0; c < kN; ++c) {
    int pivot = c;
    for (int r = c + 1; r < kN; ++r)
      if (std::fabs(a[r][c]) > std::fabs(a[pivot][c])) pivot = r;
    std::swap(a[c], a[pivot]);
    std::swap(y[c], y[pivot]);
    for (int r = c + 1; r < kN; ++r) {
      const double m = a[r][c] / a[c][c];
      for (int k = c; k < kN; ++k) a[r][k] -= m * a[c][k];
      y[r] -= m * y[c];
    }
  }
  std::array<double, kN> coef{};
  for (int r = kN - 1; r >= 0; --r) {
    double sum = y[r];
    for (int k = r + 1; k < kN; ++k) sum -= a[r][k] * coef[k];
    coef[r] = sum / a[r][r];
  }
  return coef;
}

}  // namespace

OctaveFit::OctaveFit(const LineIntegralTable& table) {
  for (int seg = 0; seg < kSegments; ++seg) {
    const auto [lo, width] = segment(seg);
    std::array<double, kN> x{}, y{};
    for (int j = 0; j < kN; ++j) {
      x[j] = 0.5 * std::cos(std::numbers::pi * (j + 0.5) / kN);
      y[j] = table.full(std::sqrt(lo + (x[j] + 0.5) * width));
    }
    const std::array<double, kN> c = interpolate(x, y);
    for (int k = 0; k < kN; ++k) coef[k][seg] = float(c[k]);
  }
}

float OctaveFit::eval(float s) const {
  if (!(s < 4.0f)) return 0.0f;
  const std::int32_t bits = std::bit_cast<std::int32_t>(s);  // −0: the last segment, as eval(v8f)
  int seg = 128 - (bits >> 23);
  seg = seg > 7 ? 7 : seg < 0 ? 0 : seg;
  const float mantissa = std::bit_cast<float>((bits & 0x007fffff) | 0x3f800000);
  const float x = seg == 7 ? s * 32.0f - 0.5f : mantissa - 1.5f;
  float p = coef[kDegree][seg];
  for (int k = kDegree - 1; k >= 0; --k) p = p * x + coef[k][seg];
  return p;
}

}  // namespace sphstream::runtime::cpu
