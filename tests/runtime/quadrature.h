// Test helpers: composite Simpson quadrature and the closed-form line integrals of the kernels —
// both independent of the library's Gauss–Legendre tables (line_integral.cpp).
#pragma once

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "runtime/core/kernel.h"

namespace sphstream::runtime::test {

// Composite Simpson over [a, b] with n (even) intervals; exact for cubics, O(Δ⁴) otherwise.
template <class F>
double simpson(F&& f, double a, double b, int n = 2000) {
  const double dx = (b - a) / n;
  double s = f(a) + f(b);
  for (int i = 1; i < n; ++i) s += (i % 2 ? 4.0 : 2.0) * f(a + i * dx);
  return s * dx / 3.0;
}

// Kernel profile w(q) as polynomial pieces in q: {q_lo, q_hi, c0..c5} with w = Σ c_n qⁿ.
struct KernelPiece {
  double lo, hi;
  double c[6];
};

inline std::vector<KernelPiece> kernel_pieces(KernelType k) {
  const double pi = std::numbers::pi;
  if (k == KernelType::CubicSplineM4)
    return {{0.0, 1.0, {1.0 / pi, 0.0, -1.5 / pi, 0.75 / pi, 0.0, 0.0}},
            {1.0, 2.0, {2.0 / pi, -3.0 / pi, 1.5 / pi, -0.25 / pi, 0.0, 0.0}}};
  // (1 − q/2)⁴ (1 + 2q) = 1 − 2.5q² + 2.5q³ − (15/16)q⁴ + q⁵/8
  const double s = 21.0 / (16.0 * pi);
  return {{0.0, 2.0, {s, 0.0, -2.5 * s, 2.5 * s, -15.0 / 16.0 * s, s / 8.0}}};
}

// Antiderivative in t of qⁿ, q = √(b² + t²): I_n = (t qⁿ + n b² I_{n−2})/(n + 1), I_0 = t,
// b² I_{−1} = b² asinh(t/b) (→ 0 as b → 0).
inline double antiderivative(int n, double b, double t) {
  const double q = std::sqrt(b * b + t * t);
  if (n == 0) return t;
  const double prev =
      n == 1 ? (b > 0.0 ? b * b * std::asinh(t / b) : 0.0) : b * b * antiderivative(n - 2, b, t);
  return (t * std::pow(q, n) + n * prev) / (n + 1);
}

// ∫_{ta}^{tb} w(√(b² + t²)) dt in closed form, ta <= tb (any signs).
inline double closed_line_integral(KernelType k, double b, double ta, double tb) {
  if (b >= 2.0) return 0.0;
  const double t_max = std::sqrt(4.0 - b * b);
  ta = std::max(ta, -t_max);
  tb = std::min(tb, t_max);
  if (!(tb > ta)) return 0.0;
  std::vector<double> cuts = {ta, tb};
  for (const auto& piece : kernel_pieces(k))
    for (double q : {piece.lo, piece.hi})
      if (q > b)
        for (double t : {-std::sqrt(q * q - b * b), std::sqrt(q * q - b * b)})
          if (t > ta && t < tb) cuts.push_back(t);
  std::sort(cuts.begin(), cuts.end());
  double sum = 0.0;
  for (std::size_t i = 0; i + 1 < cuts.size(); ++i) {
    const double t0 = cuts[i], t1 = cuts[i + 1], tm = 0.5 * (t0 + t1);
    const double qm = std::sqrt(b * b + tm * tm);
    for (const auto& piece : kernel_pieces(k)) {
      if (qm < piece.lo || qm >= piece.hi) continue;
      for (int n = 0; n < 6; ++n)
        if (piece.c[n] != 0.0)
          sum += piece.c[n] * (antiderivative(n, b, t1) - antiderivative(n, b, t0));
    }
  }
  return sum;
}

}  // namespace sphstream::runtime::test
