// Line-integral tables of the SPH kernels (line_integral.h), built by adaptive Gauss–Legendre
// quadrature in double and read back by 4-point Lagrange (cubic) interpolation.
//
// Tables (all in the dimensionless units of line_integral.h):
//   full_:    f(b) at b_i = i·kFullStep, i = −3 … 2/kFullStep + 3 (ghost nodes hold the true
//             values of the even extension f(−b) = f(b) and the zeros past b = 2), so every
//             interpolation stencil is centred.
//   partial_: G(b, a) = ∫_0^a w(√(b² + t²)) dt on the same kind of grid in b and a (steps
//             kPartialStepB, kPartialStepU), with ghosts: G(−b, a) = G(b, a), G(b, −a) = −G(b, a),
//             and G(b, a) = f(b)/2 once a >= √(4 − b²). Then g(b, u) = f(b)/2 + sign(u)·G(b, |u|).
// Quadrature splits every integral in t where the integrand is not smooth: at the kink of M4 at
// q = 1 (t = √(1 − b²)) and at the edge of the support (t = √(4 − b²)).
#include "runtime/core/line_integral.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

namespace sphstream::runtime {
namespace {

constexpr double kFullStep = 1.0 / 1024.0;
constexpr double kPartialStepB = 1.0 / 512.0;  // rows (b)
constexpr double kPartialStepU = 1.0 / 256.0;  // columns (a = |u|)
constexpr int kGhost = 3;

// 10-point Gauss–Legendre nodes and weights on [−1, 1], computed once by Newton's method on the
// Legendre polynomial P_10.
struct GaussLegendre {
  static constexpr int n = 10;
  std::array<double, n> x{}, w{};
  GaussLegendre() {
    for (int i = 0; i < n; ++i) {
      double z = std::cos(std::numbers::pi * (i + 0.75) / (n + 0.5));
      for (int it = 0; it < 100; ++it) {
        double p0 = 1.0, p1 = 0.0;
        for (int k = 1; k <= n; ++k) {
          const double p2 = p1;
          p1 = p0;
          p0 = ((2.0 * k - 1.0) * z * p1 - (k - 1.0) * p2) / k;
        }
        const double dp = n * (z * p0 - p1) / (z * z - 1.0);
        const double dz = p0 / dp;
        z -= dz;
        if (std::fabs(dz) < 1e-16) {
          x[i] = z;
          w[i] = 2.0 / ((1.0 - z * z) * dp * dp);
          break;
        }
      }
    }
  }
};

const GaussLegendre& gauss() {
  static const GaussLegendre g;
  return g;
}

struct Integrand {
  KernelType kernel;
  double b2;
  double operator()(double t) const { return kernel_w(kernel, std::sqrt(b2 + t * t)); }
};

double gl_rule(const Integrand& f, double a, double b) {
  const auto& g = gauss();
  const double c = 0.5 * (a + b), r = 0.5 * (b - a);
  double s = 0.0;
  for (int i = 0; i < GaussLegendre::n; ++i) s += g.w[i] * f(c + r * g.x[i]);
  return s * r;
}

// Adaptive bisection until two halves agree with the whole to `tol` (absolute).
double adaptive(const Integrand& f, double a, double b, double whole, int depth) {
  constexpr double tol = 1e-16;
  const double m = 0.5 * (a + b);
  const double left = gl_rule(f, a, m), right = gl_rule(f, m, b);
  if (depth <= 0 || std::fabs(left + right - whole) <= tol) return left + right;
  return adaptive(f, a, m, left, depth - 1) + adaptive(f, m, b, right, depth - 1);
}

double integrate_smooth(const Integrand& f, double a, double b) {
  if (!(b > a)) return 0.0;
  return adaptive(f, a, b, gl_rule(f, a, b), 40);
}

// ∫_{ta}^{tb} w(√(b² + t²)) dt for 0 <= ta <= tb, split at the integrand's kinks.
double integrate_t(KernelType kernel, double b, double ta, double tb) {
  const double b2 = b * b;
  if (b2 >= 4.0) return 0.0;
  const Integrand f{kernel, b2};
  const double t_max = std::sqrt(4.0 - b2);
  tb = std::min(tb, t_max);
  if (!(tb > ta)) return 0.0;
  if (kernel == KernelType::CubicSplineM4 && b2 < 1.0) {
    const double t1 = std::sqrt(1.0 - b2);
    if (ta < t1 && t1 < tb) return integrate_smooth(f, ta, t1) + integrate_smooth(f, t1, tb);
  }
  return integrate_smooth(f, ta, tb);
}

// 4-point Lagrange weights for nodes at −1, 0, 1, 2 and fraction x ∈ [0, 1).
std::array<double, 4> lagrange4(double x) {
  const double xm = x + 1.0, x1 = x - 1.0, x2 = x - 2.0;
  return {-x * x1 * x2 / 6.0, xm * x1 * x2 / 2.0, -xm * x * x2 / 2.0, xm * x * x1 / 6.0};
}

}  // namespace

LineIntegralTable::LineIntegralTable(KernelType kernel) : kernel_(kernel) {
  // f(b), with ghosts.
  const int nf = int(std::lround(2.0 / kFullStep));
  full_.assign(nf + 1 + 2 * kGhost, 0.0);
  tbb::parallel_for(0, nf + 1, [&](int i) {
    const double b = i * kFullStep;
    full_[i + kGhost] = 2.0 * integrate_t(kernel, b, 0.0, 2.0);
  });
  for (int i = 1; i <= kGhost; ++i) full_[kGhost - i] = full_[kGhost + i];

  // Float samples for the GPU.
  full_f_.resize(kFullSize);
  for (int i = 0; i < kFullSize; ++i) full_f_[i] = float(full(2.0 * i / (kFullSize - 1)));
}

void LineIntegralTable::build_partial() const {
  // G(b, a), rows in b, columns in a, cumulative in a along each row.
  const int nb = int(std::lround(2.0 / kPartialStepB)), np = int(std::lround(2.0 / kPartialStepU));
  partial_rows_ = nb + 1 + 2 * kGhost;
  partial_cols_ = np + 1 + 2 * kGhost;
  partial_.assign(std::size_t(partial_rows_) * partial_cols_, 0.0);
  auto at = [&](int r, int c) -> double& {
    return partial_[std::size_t(r + kGhost) * partial_cols_ + (c + kGhost)];
  };
  tbb::parallel_for(0, nb, [&](int r) {  // row nb (b = 2) stays zero
    const double b = r * kPartialStepB;
    double sum = 0.0;
    for (int c = 1; c <= np; ++c) {
      sum += integrate_t(kernel_, b, (c - 1) * kPartialStepU, c * kPartialStepU);
      at(r, c) = sum;
    }
    for (int c = 1; c <= kGhost; ++c) {
      at(r, -c) = -at(r, c);
      at(r, np + c) = at(r, np);
    }
  });
  for (int r = 1; r <= kGhost; ++r)
    for (int c = -kGhost; c <= np + kGhost; ++c) at(-r, c) = at(r, c);
}

void LineIntegralTable::build_partial_samples() const {
  // g(b_r, u_c) = f(b)/2 + sign(u) G(b, |u|), G(b, a) = ∫_0^a w dt summed along the row over the
  // nodes' own |u| (the columns are symmetric about u = 0: u_c = −u_{cols−1−c}).
  static_assert(kPartialCols % 2 == 0);
  constexpr int kHalf = kPartialCols / 2;
  partial_f_.resize(std::size_t(kPartialRows) * kPartialCols);
  tbb::parallel_for(0, kPartialRows, [&](int r) {
    const double b = 2.0 * r / (kPartialRows - 1), half = 0.5 * full(b);
    float* row = &partial_f_[std::size_t(r) * kPartialCols];
    double G = 0.0, a_prev = 0.0;
    for (int c = kHalf; c < kPartialCols; ++c) {
      const double u = -2.0 + 4.0 * c / (kPartialCols - 1);
      G += integrate_t(kernel_, b, a_prev, u);
      a_prev = u;
      const bool last = c == kPartialCols - 1;  // u = ±2: the whole line or nothing
      row[c] = float(last ? 2.0 * half : half + G);
      row[kPartialCols - 1 - c] = float(last ? 0.0 : half - G);
    }
  });
}

const LineIntegralTable& LineIntegralTable::get(KernelType kernel) {
  if (kernel == KernelType::WendlandC2) {
    static const LineIntegralTable wendland(KernelType::WendlandC2);
    return wendland;
  }
  static const LineIntegralTable m4(KernelType::CubicSplineM4);
  return m4;
}

double LineIntegralTable::full(double b) const {
  b = std::fabs(b);
  if (!(b < 2.0)) return 0.0;
  const double x = b / kFullStep;
  const int i = std::min(int(x), int(full_.size()) - 2 * kGhost - 2);
  const auto l = lagrange4(x - i);
  const double* p = full_.data() + i + kGhost - 1;
  return l[0] * p[0] + l[1] * p[1] + l[2] * p[2] + l[3] * p[3];
}

const std::vector<float>& LineIntegralTable::partial_samples() const {
  std::call_once(partial_samples_built_, [this] { build_partial_samples(); });
  return partial_f_;
}

double LineIntegralTable::partial(double b, double u) const {
  std::call_once(partial_built_, [this] { build_partial(); });
  return partial_at_built(b, u);
}

double LineIntegralTable::partial_at_built(double b, double u) const {
  b = std::fabs(b);
  if (!(b < 2.0) || !(u > -2.0)) return 0.0;
  if (u >= 2.0) return full(b);
  const double a = std::fabs(u);
  // Last interval starts in b and a.
  const int last_b = partial_rows_ - 2 * kGhost - 2, last_a = partial_cols_ - 2 * kGhost - 2;
  const double xb = b / kPartialStepB, xa = a / kPartialStepU;
  const int ib = std::min(int(xb), last_b), ia = std::min(int(xa), last_a);
  const auto lb = lagrange4(xb - ib), la = lagrange4(xa - ia);
  double G = 0.0;
  for (int r = 0; r < 4; ++r) {
    const double* row =
        partial_.data() + std::size_t(ib + kGhost - 1 + r) * partial_cols_ + (ia + kGhost - 1);
    G += lb[r] * (la[0] * row[0] + la[1] * row[1] + la[2] * row[2] + la[3] * row[3]);
  }
  return 0.5 * full(b) + (u < 0.0 ? -G : G);
}

}  // namespace sphstream::runtime
