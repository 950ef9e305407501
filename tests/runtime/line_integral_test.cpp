// Line-integral tables (line_integral.h) against the closed-form antiderivatives of the kernels'
// polynomial pieces (quadrature.h) and against the normalisation ∫ 2π b f(b) db = 1.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <numbers>

#include "quadrature.h"
#include "runtime/core/line_integral.h"

namespace sphstream::runtime {
namespace {

class LineIntegralTest : public ::testing::TestWithParam<KernelType> {};

// The header's contract: full and partial within 1e-9 of f(0), everywhere, including the
// neighbourhoods of the kinks (b, u near 1 for M4) and of the support edge (b → 2).
TEST_P(LineIntegralTest, FullMatchesClosedForm) {
  const KernelType k = GetParam();
  const auto& table = LineIntegralTable::get(k);
  const double f0 = test::closed_line_integral(k, 0.0, -2.0, 2.0);
  double worst = 0.0;
  for (double b = 0.0; b < 2.05; b += 0.000731) {
    const double exact = test::closed_line_integral(k, b, -2.0, 2.0);
    worst = std::max(worst, std::fabs(table.full(b) - exact));
  }
  for (double b : {0.0, 0.999999, 1.0, 1.000001, 1.9999, 2.0})
    worst = std::max(worst, std::fabs(table.full(b) - test::closed_line_integral(k, b, -2, 2)));
  EXPECT_LT(worst, 1e-9 * f0);
  EXPECT_EQ(table.full(2.0), 0.0);
  EXPECT_EQ(table.full(-0.3), table.full(0.3));
}

TEST_P(LineIntegralTest, PartialMatchesClosedForm) {
  const KernelType k = GetParam();
  const auto& table = LineIntegralTable::get(k);
  const double f0 = test::closed_line_integral(k, 0.0, -2.0, 2.0);
  double worst = 0.0;
  for (double b = 0.0; b < 2.02; b += 0.00937)
    for (double u = -2.1; u < 2.1; u += 0.00613) {
      const double exact = test::closed_line_integral(k, b, -2.0, u);
      worst = std::max(worst, std::fabs(table.partial(b, u) - exact));
    }
  EXPECT_LT(worst, 1e-9 * f0);
  EXPECT_EQ(table.partial(0.5, -2.0), 0.0);
  EXPECT_EQ(table.partial(0.5, 2.0), table.full(0.5));
  EXPECT_NEAR(table.partial(0.5, 0.0), 0.5 * table.full(0.5), 1e-12);
}

// ∫_0^2 2π b f(b) db = ∫ W dV = 1. Simpson on [0, 1] and [1, 2] (f is C³ with (1−b)^3.5 and
// (2−b)^3.5 terms at the pieces' edges) with 4000 intervals: error << 1e-10.
TEST_P(LineIntegralTest, ProjectedKernelIsNormalised) {
  const auto& table = LineIntegralTable::get(GetParam());
  auto f = [&](double b) { return 2.0 * std::numbers::pi * b * table.full(b); };
  EXPECT_NEAR(test::simpson(f, 0.0, 1.0, 4000) + test::simpson(f, 1.0, 2.0, 4000), 1.0, 1e-10);
}

// The float samples the GPU uploads: the documented abscissae, float rounding only (2^-24 of
// f(0), plus the 1e-9 of the table); the partial samples are integrated at their own nodes,
// each of which is checked.
TEST_P(LineIntegralTest, FloatSamplesFollowTheLayout) {
  const KernelType k = GetParam();
  const auto& table = LineIntegralTable::get(k);
  const double f0 = table.full(0.0);
  const auto& full = table.full_samples();
  ASSERT_EQ(full.size(), std::size_t(LineIntegralTable::kFullSize));
  for (int i = 0; i < LineIntegralTable::kFullSize; i += 7) {
    const double b = 2.0 * i / (LineIntegralTable::kFullSize - 1);
    EXPECT_NEAR(full[i], test::closed_line_integral(k, b, -2, 2), 1e-7 * f0) << i;
  }
  const auto& part = table.partial_samples();
  const int rows = LineIntegralTable::kPartialRows, cols = LineIntegralTable::kPartialCols;
  ASSERT_EQ(part.size(), std::size_t(rows) * cols);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      const double b = 2.0 * r / (rows - 1), u = -2.0 + 4.0 * c / (cols - 1);
      EXPECT_NEAR(part[std::size_t(r) * cols + c], test::closed_line_integral(k, b, -2, u),
                  1e-7 * f0);
    }
}

INSTANTIATE_TEST_SUITE_P(Kernels, LineIntegralTest,
                         ::testing::Values(KernelType::CubicSplineM4, KernelType::WendlandC2),
                         [](const auto& info) { return std::string(kernel_name(info.param)); });

// f(0) in closed form: M4 2·(1/π)(3/4) = 1.5/π; Wendland C2 2·(21/16π)·(1/2)... via the pieces;
// the closed form itself checked against Simpson, so the reference is not trusted blindly.
TEST(LineIntegral, ClosedFormReferenceAgreesWithSimpson) {
  for (KernelType k : {KernelType::CubicSplineM4, KernelType::WendlandC2})
    for (double b : {0.0, 0.3, 0.99, 1.4, 1.97}) {
      const double tmax = std::sqrt(4.0 - b * b);
      auto f = [&](double t) { return kernel_w(k, std::sqrt(b * b + t * t)); };
      const double t1 = b < 1.0 ? std::sqrt(1.0 - b * b) : 0.0;
      const double simpson =
          2.0 * (test::simpson(f, 0.0, t1, 20000) + test::simpson(f, t1, tmax, 20000));
      EXPECT_NEAR(test::closed_line_integral(k, b, -2.0, 2.0), simpson, 1e-12) << b;
    }
  EXPECT_NEAR(test::closed_line_integral(KernelType::CubicSplineM4, 0.0, -2, 2),
              1.5 / std::numbers::pi, 1e-14);
}

}  // namespace
}  // namespace sphstream::runtime
