// FrameBudget (runtime/stream/frame_budget.h) on synthetic frame costs: the fitted model is the
// cost's line, the budget converges to the particles whose predicted time is the target, steps
// are damped to ×2 / ÷2, a resting camera doubles up to the ceiling, and the budget stays within
// its floor and ceiling.
#include <gtest/gtest.h>

#include <algorithm>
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

// A grid whose ray casting costs 0.18 s at the user's cell size, s times less at s times the
// cell (the lattice's samples along each ray), plus 1 µs a particle.
double grid_cost(std::uint64_t n, double s) { return 0.18 / s + 1e-6 * double(n); }

// A target below the grid's fixed cost: λ alone cannot meet it, so the grid coarsens (√2 a step)
// until the fixed cost is at most half the target (s = 8, the first step there: 0.0225 s of
// 0.05), and the particles take the rest: 27 500 of them; the frames then meet the target. A
// resting camera then halves the scale each frame and doubles the particles: the still view ends at
// the user's grid and the ceiling, the exact frame.
TEST(FrameBudget, AFixedCostAboveTheTargetCoarsensTheGrid) {
  FrameBudget b(0.05, 1'000'000, 1'000, 16.0);
  double s = 1.0;
  std::uint64_t n = 0;
  for (int k = 0; k < 60; ++k) {
    n = b.next(false);
    s = b.grid_scale();
    b.observe(n, grid_cost(n, s));
  }
  EXPECT_NEAR(s, 8.0, 1e-9);
  EXPECT_NEAR(double(n), 27'500.0, 275.0);
  EXPECT_NEAR(grid_cost(n, s), 0.05, 0.001);
  for (int k = 0; k < 8; ++k) {
    const double before = b.grid_scale();
    n = b.next(true);
    EXPECT_EQ(b.grid_scale(), std::max(1.0, before / 2.0)) << "resting frame " << k;
    b.observe(n, grid_cost(n, b.grid_scale()));
  }
  for (int k = 0; k < 8; ++k) {
    n = b.next(true);
    b.observe(n, grid_cost(n, b.grid_scale()));
  }
  EXPECT_EQ(b.grid_scale(), 1.0);
  EXPECT_EQ(n, 1'000'000u);
  // Moving again: the grid coarsens back to where the target holds.
  for (int k = 0; k < 60; ++k) {
    n = b.next(false);
    b.observe(n, grid_cost(n, b.grid_scale()));
  }
  EXPECT_NEAR(b.grid_scale(), 8.0, 1e-9);
  EXPECT_NEAR(grid_cost(n, b.grid_scale()), 0.05, 0.001);
}

// Without a fixed cost the grid stays the user's; with max_grid_scale 1 it never moves.
TEST(FrameBudget, TheGridStaysWhereParticlesAloneMeetTheTarget) {
  FrameBudget b(0.05, 1'000'000, 1'000, 16.0);
  std::uint64_t n = 0;
  for (int k = 0; k < 40; ++k) {
    n = b.next(false);
    b.observe(n, 1e-6 * double(n) + 0.002);
    EXPECT_EQ(b.grid_scale(), 1.0) << "frame " << k;
  }
  EXPECT_NEAR(double(n), 48'000.0, 100.0);
  FrameBudget fixed(0.05, 1'000'000, 1'000);
  for (int k = 0; k < 40; ++k) {
    n = fixed.next(false);
    fixed.observe(n, grid_cost(n, 1.0));
    EXPECT_EQ(fixed.grid_scale(), 1.0);
  }
  EXPECT_EQ(n, 1'000u);  // the floor: the target is out of reach
}

}  // namespace
}  // namespace sphstream::runtime
