// Kernel profiles (kernel.h): normalisation, second moments and derivatives, checked by
// quadrature and finite differences for both kernels.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "quadrature.h"
#include "runtime/core/kernel.h"

namespace sphstream::runtime {
namespace {

class KernelTest : public ::testing::TestWithParam<KernelType> {};

// Simpson on each smooth piece ([0, 1], [1, 2]: M4 has a kink in w''' at q = 1) with 2000
// intervals: the integrands are polynomials of degree <= 7, so the error is ~Δ⁴·|f''''|/180
// ≈ 1e-14; 1e-12 leaves room for rounding.
TEST_P(KernelTest, NormalisedToUnitIntegral) {
  const KernelType k = GetParam();
  auto f = [&](double q) { return 4.0 * std::numbers::pi * q * q * kernel_w(k, q); };
  EXPECT_NEAR(test::simpson(f, 0.0, 1.0) + test::simpson(f, 1.0, 2.0), 1.0, 1e-12);
  EXPECT_EQ(kernel_w(k, 2.0), 0.0);
  EXPECT_EQ(kernel_w(k, 3.0), 0.0);
}

TEST_P(KernelTest, VarianceConstantMatchesQuadrature) {
  const KernelType k = GetParam();
  auto f = [&](double q) { return 4.0 * std::numbers::pi * std::pow(q, 4) * kernel_w(k, q); };
  EXPECT_NEAR(test::simpson(f, 0.0, 1.0) + test::simpson(f, 1.0, 2.0), kernel_variance(k), 1e-12);
}

// Central differences with step 1e-5: truncation ~Δ²|w'''|/6 ≈ 1e-10, rounding ~1e-16/Δ.
TEST_P(KernelTest, DerivativeMatchesFiniteDifferences) {
  const KernelType k = GetParam();
  const double step = 1e-5;
  for (double q = 0.013; q < 2.0; q += 0.0371) {
    const double fd = (kernel_w(k, q + step) - kernel_w(k, q - step)) / (2.0 * step);
    EXPECT_NEAR(kernel_dw_dq(k, q), fd, 1e-9) << "q = " << q;
  }
  EXPECT_EQ(kernel_dw_dq(k, 0.0), 0.0);
  EXPECT_EQ(kernel_dw_dq(k, 2.5), 0.0);
}

TEST_P(KernelTest, ScalesWithSmoothingLength) {
  const KernelType k = GetParam();
  // W(r, h) = w(r/h)/h³: the 3D integral stays 1 for any h.
  const double h = 0.37;
  auto f = [&](double r) { return 4.0 * std::numbers::pi * r * r * kernel_W(k, r, h); };
  EXPECT_NEAR(test::simpson(f, 0.0, h) + test::simpson(f, h, 2.0 * h), 1.0, 1e-12);
}

INSTANTIATE_TEST_SUITE_P(Kernels, KernelTest,
                         ::testing::Values(KernelType::CubicSplineM4, KernelType::WendlandC2),
                         [](const auto& info) { return std::string(kernel_name(info.param)); });

TEST(Kernel, ParseNames) {
  EXPECT_EQ(parse_kernel("m4"), KernelType::CubicSplineM4);
  EXPECT_EQ(parse_kernel("wendland2"), KernelType::WendlandC2);
  EXPECT_THROW(parse_kernel("gaussian"), std::invalid_argument);
}

}  // namespace
}  // namespace sphstream::runtime
