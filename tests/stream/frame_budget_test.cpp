// FrameBudget (runtime/stream/frame_budget.h) on synthetic frame costs: the fitted model is the
// cost's line, the budget converges to the particles whose predicted time is the target, steps
// are damped to ×2 / ÷2, a resting camera doubles up to the ceiling, and the budget stays within
// its floor and ceiling.
#include <gtest/gtest.h>

#include <cmath>

#include "runtime/stream/frame_budget.h"

namespace sphstream::runtime {
namespace {

// t = 0.01 s + 1 µs per particle, exactly.
double cost(std::uint64_t n) { return 0.01 + 1e-6 * double(n); }

TEST(FrameBudget, ConvergesToTheTargetOfALinearCost) {
  FrameBudget b(0.05, 10'000'000);
  std::uint64_t n = b.next(false);
  EXPECT_EQ(n, FrameBudget::kFirstGuess);  // nothing measured yet
  b.observe(n, cost(n));
  n = b.next(false);  // proportional from one frame: 0.04/(0.11/1e5) = 36364, damped to 5e4
  EXPECT_EQ(n, FrameBudget::kFirstGuess / 2);
  b.observe(n, cost(n));
  // Two distinct n fit the line exactly: a = 0.01, b = 1e-6, so n = (0.05 − 0.01)/1e-6.
  EXPECT_NEAR(b.fixed_seconds(), 0.01, 1e-9);
  EXPECT_NEAR(b.seconds_per_particle(), 1e-6, 1e-12);
  n = b.next(false);
  EXPECT_NEAR(double(n), 40000.0, 1.0);
  // Once the window holds only that n the model is proportional through it, which keeps it.
  for (int k = 0; k < 12; ++k) {
    b.observe(n, cost(n));
    n = b.next(false);
  }
  EXPECT_NEAR(double(n), 40000.0, 1.0);
  EXPECT_NEAR(b.predict(n), 0.05, 2e-6);  // one particle of truncation: 1.25e-6
}

TEST(FrameBudget, StepsAreDampedAndClamped) {
  FrameBudget b(1000.0, 50'000, 2'000);  // a target only the ceiling approaches
  b.observe(3'000, cost(3'000));
  EXPECT_EQ(b.next(false), 6'000u);  // at most twice the last frame's
  b.observe(6'000, cost(6'000));
  EXPECT_EQ(b.next(false), 12'000u);
  for (std::uint64_t n = 12'000; n < 50'000; n *= 2) b.observe(n, cost(n));
  EXPECT_EQ(b.next(false), 50'000u);  // the ceiling (the memory budget's)
  FrameBudget tight(1e-9, 50'000, 2'000);
  tight.observe(40'000, cost(40'000));
  EXPECT_EQ(tight.next(false), 20'000u);  // at most halved
  for (int k = 0; k < 10; ++k) tight.observe(tight.next(false), 0.01);
  EXPECT_EQ(tight.next(false), 2'000u);  // the floor
}

TEST(FrameBudget, ARestingCameraRefinesToTheCeiling) {
  FrameBudget b(1e-6, 64'000, 1'000);  // no frame meets the target
  b.observe(1'000, cost(1'000));
  std::uint64_t n = 1'000;
  for (int k = 0; k < 6; ++k) {
    const std::uint64_t next = b.next(true);
    EXPECT_EQ(next, std::min<std::uint64_t>(2 * n, 64'000));
    n = next;
    b.observe(n, cost(n));
  }
  EXPECT_EQ(n, 64'000u);
}

// Constant n (one point repeated): a line through the origin, t = b·n.
TEST(FrameBudget, OneDistinctFrameSizeIsProportional) {
  FrameBudget b(0.02, 1'000'000);
  for (int k = 0; k < 3; ++k) b.observe(10'000, 0.04);
  EXPECT_EQ(b.fixed_seconds(), 0.0);
  EXPECT_NEAR(b.seconds_per_particle(), 4e-6, 1e-15);
  EXPECT_EQ(b.next(false), 5'000u);
}

}  // namespace
}  // namespace sphstream::runtime
