// kNN smoothing lengths and SPH densities against brute force over all pairs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "formats/input_error.h"
#include "generate/counter_rng.h"
#include "generate/kd_tree.h"
#include "generate/sph_density.h"

namespace sphstream::gen {
namespace {

using runtime::KernelType;

// Brute-force support radius 2h: the k-th smallest distance from i to every particle (itself
// included, at 0), with the same arithmetic as the tree (squared differences, then sqrt).
std::vector<double> brute_support(const formats::ParticleBatch& b, int k) {
  const std::size_t n = b.size();
  std::vector<double> out(n), d2(n);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < n; ++j) {
      const double dx = b.x[i] - b.x[j], dy = b.y[i] - b.y[j], dz = b.z[i] - b.z[j];
      d2[j] = dx * dx + dy * dy + dz * dz;
    }
    std::nth_element(d2.begin(), d2.begin() + (k - 1), d2.end());
    out[i] = std::sqrt(d2[k - 1]);
  }
  return out;
}

// Points on a dyadic lattice (multiples of 2^-16 in [0, 1)), clustered like a small Plummer-ish
// blob plus a uniform background: every coordinate difference and squared distance is exact in
// double, relative to any dyadic centre too, so the tree and brute force must agree bit for bit.
formats::ParticleBatch dyadic_points(std::size_t n, std::uint64_t seed) {
  const CounterRng rng(seed, 7);
  formats::ParticleBatch b;
  for (std::size_t i = 0; i < n; ++i) {
    const bool clump = i % 2 == 0;
    double p[3];
    for (int a = 0; a < 3; ++a) {
      const double u = rng.uniform(3 * i + a);
      const double v = clump ? 0.5 + 0.02 * (u - 0.5) * std::abs(u - 0.5) * 8 : u;
      p[a] = std::floor(v * 65536.0) / 65536.0;
    }
    b.x.push_back(p[0]);
    b.y.push_back(p[1]);
    b.z.push_back(p[2]);
    b.mass.push_back(1.0 + (i % 5));
  }
  return b;
}

TEST(SphDensity, KnnSupportEqualsBruteForceExactly) {
  for (int k : {2, 8, 33, 64}) {
    formats::ParticleBatch b = dyadic_points(3000, 11);
    compute_knn_h_and_density(b, k, KernelType::CubicSplineM4);
    const std::vector<double> ref = brute_support(b, k);
    for (std::size_t i = 0; i < b.size(); ++i) {
      ASSERT_EQ(2.0 * b.h[i], ref[i]) << "k " << k << " particle " << i;
    }
  }
}

TEST(SphDensity, DensityEqualsBruteForceSum) {
  for (KernelType kernel : {KernelType::CubicSplineM4, KernelType::WendlandC2}) {
    formats::ParticleBatch b = dyadic_points(2000, 5);
    compute_knn_h_and_density(b, 40, kernel);
    for (std::size_t i = 0; i < b.size(); ++i) {
      double rho = 0.0;  // every particle, not just the neighbours; self included
      for (std::size_t j = 0; j < b.size(); ++j) {
        const double dx = b.x[i] - b.x[j], dy = b.y[i] - b.y[j], dz = b.z[i] - b.z[j];
        rho +=
            b.mass[j] * runtime::kernel_W(kernel, std::sqrt(dx * dx + dy * dy + dz * dz), b.h[i]);
      }
      // Same terms (those beyond 2h are exactly 0), summed in another order: a few ulps.
      ASSERT_NEAR(b.density[i], rho, 1e-13 * rho) << "particle " << i;
    }
  }
}

TEST(SphDensity, TreeMatchesBruteForceOnGeneralDoubles) {
  // Non-dyadic positions around a large offset: the tree works relative to the box centre, so
  // only rounding of the differences separates it from brute force (relative 1e-12 is ~1e4 ulps
  // of margin on distances of order 1e-3 next to coordinates of order 1e3).
  const CounterRng rng(3, 0);
  formats::ParticleBatch b;
  for (std::size_t i = 0; i < 1500; ++i) {
    b.x.push_back(1000.0 + std::pow(rng.uniform(3 * i), 3.0));
    b.y.push_back(-1000.0 + rng.uniform(3 * i + 1));
    b.z.push_back(0.1 * rng.uniform(3 * i + 2));
    b.mass.push_back(1.0);
  }
  compute_knn_h_and_density(b, 16);
  const std::vector<double> ref = brute_support(b, 16);
  for (std::size_t i = 0; i < b.size(); ++i) ASSERT_NEAR(2.0 * b.h[i], ref[i], 1e-12 * ref[i]);
}

TEST(SphDensity, KdTreeReturnsTheKNearestIndices) {
  std::vector<Vec3> pts;
  const CounterRng rng(9, 1);
  for (std::size_t i = 0; i < 800; ++i)
    pts.push_back({rng.uniform(3 * i), rng.uniform(3 * i + 1), rng.uniform(3 * i + 2)});
  const KdTree tree(pts, 4);
  std::vector<Neighbour> got;
  for (std::size_t q = 0; q < pts.size(); q += 37) {
    tree.knn(pts[q], 10, got);
    std::vector<std::pair<double, std::uint32_t>> all;
    for (std::uint32_t j = 0; j < pts.size(); ++j) {
      const double dx = pts[q][0] - pts[j][0], dy = pts[q][1] - pts[j][1],
                   dz = pts[q][2] - pts[j][2];
      all.push_back({dx * dx + dy * dy + dz * dz, j});
    }
    std::sort(all.begin(), all.end());
    std::vector<std::pair<double, std::uint32_t>> mine;
    for (const auto& n : got) mine.push_back({n.d2, n.index});
    std::sort(mine.begin(), mine.end());
    all.resize(10);
    EXPECT_EQ(mine, all) << "query " << q;  // random doubles: no ties
  }
}

TEST(SphDensity, RejectsBadArguments) {
  formats::ParticleBatch b = dyadic_points(10, 1);
  EXPECT_THROW(compute_knn_h_and_density(b, 1), std::invalid_argument);
  EXPECT_THROW(compute_knn_h_and_density(b, 11), std::invalid_argument);
  // Five coincident particles with k = 5: particle 0 and its 4 nearest others all at one point.
  for (int i = 1; i < 5; ++i) b.x[i] = b.x[0], b.y[i] = b.y[0], b.z[i] = b.z[0];
  EXPECT_THROW(compute_knn_h_and_density(b, 5), formats::InputError);
}

TEST(SphDensity, PoissonBiasFormula) {
  // M4: w(0) = 1/pi, so the self term is 32/3 mean neighbour weights.
  EXPECT_NEAR(poisson_knn_density_bias(64, KernelType::CubicSplineM4), 1.0 + (32.0 / 3.0) / 62.0,
              1e-15);
  EXPECT_NEAR(poisson_knn_density_bias(64, KernelType::WendlandC2), 1.0 + 14.0 / 62.0, 1e-14);
}

}  // namespace
}  // namespace sphstream::gen
