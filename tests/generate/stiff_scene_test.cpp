// The stiff scene: the h contrast between its clusters, the offset, and that positions (and the
// smoothing lengths computed from them) keep full double precision 1e9 from the origin.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "generate/stiff_scene.h"

namespace sphstream::gen {
namespace {

double median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

std::vector<double> slice(const std::vector<double>& v, std::size_t a, std::size_t b) {
  return {v.begin() + a, v.begin() + b};
}

StiffOptions small_scene(double offset) {
  StiffOptions o;
  o.n = 20000;
  o.seed = 5;
  o.offset = offset;
  return o;
}

TEST(StiffScene, SmoothingLengthsDifferByMoreThan1e3) {
  const StiffScene s = make_stiff(small_scene(1e9));
  const auto& b = s.batch;
  ASSERT_EQ(b.size(), 20000u);
  ASSERT_EQ(s.wide_count, 10000u);
  const double wide = median(slice(b.h, 0, s.wide_count));
  const double dense = median(slice(b.h, s.wide_count, b.size()));
  EXPECT_GT(wide / dense, 1e3);
  std::printf("median h: wide %.4g, dense %.4g, ratio %.4g; h range %.3g .. %.3g\n", wide, dense,
              wide / dense, *std::min_element(b.h.begin(), b.h.end()),
              *std::max_element(b.h.begin(), b.h.end()));
  // Masses: M/N per cluster.
  EXPECT_EQ(b.mass.front(), 1.0 / 10000);
  EXPECT_EQ(b.mass.back(), 1e-2 / 10000);
}

TEST(StiffScene, OffsetIsAppliedToEveryCoordinate) {
  const StiffScene s = make_stiff(small_scene(1e9));
  const auto& b = s.batch;
  EXPECT_EQ(s.wide_center[0], 1e9);
  EXPECT_EQ(s.dense_center[0], 1e9 + 2.0);
  // Medians of the coordinates sit at the cluster centres: the median of a Plummer coordinate is
  // its centre, with standard error ~ 1.25 a / sqrt(n) (< 0.02 a here; bound 0.05 a).
  const std::size_t w = s.wide_count;
  const std::vector<const std::vector<double>*> xyz{&b.x, &b.y, &b.z};
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(median(slice(*xyz[a], 0, w)), s.wide_center[a], 0.05 * s.wide_scale);
    EXPECT_NEAR(median(slice(*xyz[a], w, b.size())), s.dense_center[a], 0.05 * s.dense_scale);
  }
}

TEST(StiffScene, PositionsAndSmoothingLengthsKeepDoublePrecision) {
  const StiffScene far = make_stiff(small_scene(1e9));
  const StiffScene near = make_stiff(small_scene(0.0));
  // The same scene at the origin, shifted: each stored coordinate is the exact sum rounded once,
  // so it is within half an ulp of 1e9 (2^-24 = 5.96e-8) of offset + near coordinate.
  const double half_ulp = 0.5 * (std::nextafter(1e9, 2e9) - 1e9);
  const auto& a = far.batch;
  const auto& b = near.batch;
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_LE(std::abs(a.x[i] - 1e9 - b.x[i]), half_ulp * 1.0000001) << i;
    ASSERT_LE(std::abs(a.y[i] - 1e9 - b.y[i]), half_ulp * 1.0000001) << i;
    ASSERT_LE(std::abs(a.z[i] - 1e9 - b.z[i]), half_ulp * 1.0000001) << i;
  }
  // Each point moved by at most sqrt(3) half-ulps, so every distance, and so the k-th neighbour
  // distance 2h, changes by at most 2 sqrt(3) half-ulps = 2.1e-7 (+ rounding of the tree's
  // relative coordinates, ~1e-16 relative).
  for (std::size_t i = 0; i < a.size(); ++i)
    ASSERT_LE(std::abs(2 * a.h[i] - 2 * b.h[i]), 2 * std::sqrt(3.0) * half_ulp * 1.0001) << i;
  // The dense cluster's positions are resolved: its 10^4 x-coordinates spread over ~2e-3 (about
  // 1.7e4 ulps of 1e9), so most stay distinct in double (core crowding merges some), while as
  // float32 (ulp 64 at 1e9) they all collapse onto one or two values.
  std::vector<double> dx = slice(a.x, far.wide_count, a.size());
  std::vector<float> fx(dx.begin(), dx.end());
  std::sort(dx.begin(), dx.end());
  std::sort(fx.begin(), fx.end());
  EXPECT_GT(std::unique(dx.begin(), dx.end()) - dx.begin(), 5000);
  EXPECT_LE(std::unique(fx.begin(), fx.end()) - fx.begin(), 2);
}

}  // namespace
}  // namespace sphstream::gen
