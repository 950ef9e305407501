// The ray march's float log and exp (runtime/cpu/fast_math.h) against double std::log, std::exp
// and std::expm1, over every range the march can hand them. The bounds are fast_math.h's error
// analysis: a float result rounds to 6e-8 relative, the polynomials add less than that.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "runtime/cpu/fast_math.h"

namespace sphstream::test {
namespace {

using runtime::cpu::fast_exp;
using runtime::cpu::fast_log;
using runtime::cpu::one_minus_exp_neg;

// x = 2^(e/16) over all positive finite floats, subnormals included, and a sweep of mantissas
// across the √2 split.
TEST(FastMath, LogIsAccurateOverEveryPositiveFloat) {
  double worst = 0.0;
  for (int e = -149 * 16; e < 128 * 16; ++e)
    for (const float m : {1.0f, 1.0001f, 1.2f, 1.41421f, 1.41422f, 1.7f, 1.9999f}) {
      const float x = std::ldexp(m, e / 16) * std::exp2(float(e % 16) / 16.0f);
      if (!(x > 0.0f) || !std::isfinite(x)) continue;
      const double exact = std::log(double(x));
      const double error = std::abs(double(fast_log(x)) - exact);
      // Rounding of the float result (6e-8·|log x|), the series and the ln 2 split (1.2e-7).
      ASSERT_LE(error, 1.2e-7 + 1.2e-7 * std::abs(exact)) << "x = " << x;
      worst = std::max(worst, error / (1.0 + std::abs(exact)));
    }
  EXPECT_GT(worst, 0.0);  // the sweep ran
  EXPECT_NEAR(fast_log(1.0f), 0.0f, 1e-7f);
  const float tiny = std::numeric_limits<float>::denorm_min();  // 2^-149
  EXPECT_NEAR(fast_log(tiny), -149.0 * std::log(2.0), 2e-5);
}

TEST(FastMath, ExpIsAccurateOnTheNegativeAxis) {
  for (double x = -87.0 + 1.0 / 1024.0; x <= 0.0; x += 1.0 / 1024.0) {
    const double exact = std::exp(double(float(x)));
    ASSERT_NEAR(fast_exp(float(x)) / exact, 1.0, 3e-7) << "x = " << x;
  }
  EXPECT_EQ(fast_exp(0.0f), 1.0f);
  EXPECT_EQ(fast_exp(-88.0f), 0.0f);  // below −87: 0 (e^−87 = 1.6e-38 is below any ray's weight)
  EXPECT_EQ(fast_exp(-1e30f), 0.0f);
}

// 1 − e^{−τ} keeps its relative precision for τ → 0, where 1 − exp(−τ) would lose every digit.
TEST(FastMath, OneMinusExpHasNoCancellation) {
  for (double lt = -30.0; lt <= 2.0; lt += 1.0 / 256.0) {
    const float tau = float(std::pow(10.0, lt));
    const double exact = -std::expm1(-double(tau));
    ASSERT_NEAR(one_minus_exp_neg(tau) / exact, 1.0, 5e-7) << "tau = " << tau;
  }
  EXPECT_EQ(one_minus_exp_neg(0.0f), 0.0f);
  EXPECT_EQ(one_minus_exp_neg(1e30f), 1.0f);
}

}  // namespace
}  // namespace sphstream::test
