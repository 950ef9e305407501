// The octave polynomials of f(b²) (runtime/cpu/column_kernel.h) against the double line-integral
// tables they were fitted to, for both kernels, and the vector evaluation against the scalar one.
#include "runtime/cpu/column_kernel.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>

namespace sphstream::runtime::cpu {
namespace {

// Every s of a fine grid over [0, 4], and the ends of each segment from both sides.
TEST(OctaveFit, FollowsTheLineIntegralWithinTheFloatTablesError) {
  for (const KernelType kernel : {KernelType::CubicSplineM4, KernelType::WendlandC2}) {
    const LineIntegralTable& table = LineIntegralTable::get(kernel);
    const OctaveFit fit(table);
    const double f0 = table.full(0.0);
    double worst = 0.0, worst_s = 0.0;
    auto check = [&](float s) {
      const double err = std::fabs(fit.eval(s) - table.full(std::sqrt(double(s)))) / f0;
      if (err > worst) worst = err, worst_s = s;
    };
    for (int i = 0; i <= 400000; ++i) check(float(4.0 * i / 400000));
    for (int seg = 0; seg <= 6; ++seg) {
      const float edge = std::ldexp(1.0f, 1 - seg);
      check(std::nextafter(edge, 0.0f));
      check(edge);
    }
    check(1e-30f);
    check(std::numeric_limits<float>::denorm_min());
    std::printf("%s: max |fit − f| = %.2e of f(0) at s = %g\n", kernel_name(kernel), worst,
                worst_s);
    // The float table the GL renderer interpolates errs by up to 1e-7 of f(0) and float
    // rounding adds a few 1e-8; the polynomials were measured at 5e-7 (M4), 1e-6 allows for the
    // other kernel and the float Horner steps.
    EXPECT_LT(worst, 1e-6) << kernel_name(kernel);
  }
}

TEST(OctaveFit, IsZeroFromTheSupportsEdgeAndForNaN) {
  const OctaveFit fit(LineIntegralTable::get(KernelType::CubicSplineM4));
  for (const float s : {4.0f, 4.5f, 1e30f, std::numeric_limits<float>::infinity(),
                        std::numeric_limits<float>::quiet_NaN()})
    EXPECT_EQ(fit.eval(s), 0.0f) << s;
  EXPECT_NEAR(fit.eval(-0.0f), fit.eval(0.0f), 0.0f);
  EXPECT_GT(fit.eval(std::nextafter(4.0f, 0.0f)), -1e-9f);
}

TEST(OctaveFit, VectorLanesEqualTheScalarEvaluation) {
  const OctaveFit fit(LineIntegralTable::get(KernelType::CubicSplineM4));
  const float cases[] = {0.0f, -0.0f, 1e-40f, 1e-3f,  0.03f, 1.0f / 32, 0.1f, 0.25f,
                         0.7f, 1.0f,  1.5f,   2.0f,   3.3f,  3.999f,    4.0f, 7.0f,
                         1e9f, 0.5f,  0.06f,  0.125f, 2.5f,  0.9f};
  constexpr int n = sizeof cases / sizeof cases[0];
  for (int at = 0; at < n; at += 8) {
    v8f s{};
    for (int l = 0; l < 8; ++l) s[l] = cases[(at + l) % n];
    const v8f f = fit.eval(s);
    for (int l = 0; l < 8; ++l) EXPECT_EQ(f[l], fit.eval(float(s[l]))) << s[l];
  }
}

}  // namespace
}  // namespace sphstream::runtime::cpu
