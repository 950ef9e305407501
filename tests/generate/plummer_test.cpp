// Plummer sampling against the analytic profiles: the enclosed-mass CDF (Kolmogorov-Smirnov),
// isotropy, total mass, InternalEnergy, the SPH density in radial bins, determinism.
#include <gtest/gtest.h>

#include <oneapi/tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "generate/plummer.h"
#include "generate/sph_density.h"

namespace sphstream::gen {
namespace {

std::vector<double> radii(const formats::ParticleBatch& b, const std::array<double, 3>& c) {
  std::vector<double> r(b.size());
  for (std::size_t i = 0; i < b.size(); ++i)
    r[i] = std::hypot(b.x[i] - c[0], b.y[i] - c[1], b.z[i] - c[2]);
  return r;
}

TEST(Plummer, RadialMassProfileMatchesAnalyticCdf) {
  PlummerOptions o;
  o.n = 20000;
  o.seed = 3;
  o.scale = 2.5;
  o.mass = 7.0;
  o.center = {10.0, -3.0, 0.5};
  o.compute_sph = false;
  const auto b = make_plummer(o);
  std::vector<double> r = radii(b, o.center);
  std::sort(r.begin(), r.end());
  // The exact distribution sampled is the analytic M(r) truncated at r_t = 50a, renormalised.
  const double ft = plummer_truncated_fraction(o.truncation);
  EXPECT_NEAR(ft, std::pow(2500.0 / 2501.0, 1.5), 1e-15);
  double d = 0.0;
  for (std::size_t i = 0; i < r.size(); ++i) {
    const double f = plummer_enclosed_mass(o.mass, o.scale, r[i]) / (o.mass * ft);
    d = std::max({d, std::abs(f - double(i) / r.size()), std::abs(f - double(i + 1) / r.size())});
  }
  // Kolmogorov-Smirnov: P(sqrt(N) D > 1.949) = 0.001 for a correct sampler.
  EXPECT_LT(d, 1.949 / std::sqrt(double(r.size())));
  EXPECT_LE(r.back(), o.truncation * o.scale * (1 + 1e-12));
  // Against the untruncated M(r) the CDF differs by at most 1 - f_t = 6.0e-4 more.
  EXPECT_LT(1.0 - ft, 6.1e-4);
}

TEST(Plummer, DirectionsAreIsotropic) {
  PlummerOptions o;
  o.n = 30000;
  o.compute_sph = false;
  const auto b = make_plummer(o);
  const std::vector<double> r = radii(b, o.center);
  double mean[3] = {0, 0, 0}, mean_z2 = 0;
  for (std::size_t i = 0; i < b.size(); ++i) {
    mean[0] += b.x[i] / r[i], mean[1] += b.y[i] / r[i], mean[2] += b.z[i] / r[i];
    mean_z2 += (b.z[i] / r[i]) * (b.z[i] / r[i]);
  }
  const double n = double(b.size());
  // Each direction cosine of a uniform direction has mean 0, variance 1/3; cos^2 has mean 1/3,
  // variance 1/5 - 1/9 = 4/45. Bound: 4 standard errors.
  for (double m : mean) EXPECT_LT(std::abs(m / n), 4.0 * std::sqrt(1.0 / 3.0 / n));
  EXPECT_NEAR(mean_z2 / n, 1.0 / 3.0, 4.0 * std::sqrt(4.0 / 45.0 / n));
}

TEST(Plummer, MassesAndInternalEnergy) {
  PlummerOptions o;
  o.n = 5000;
  o.mass = 3.0;
  o.scale = 0.5;
  o.compute_sph = false;
  const auto b = make_plummer(o);
  double total = 0;
  for (double m : b.mass) {
    EXPECT_EQ(m, 3.0 / 5000);
    total += m;
  }
  EXPECT_NEAR(total, 3.0, 1e-12);
  const auto& u = b.fields.at("InternalEnergy");
  const std::vector<double> r = radii(b, o.center);
  for (std::size_t i = 0; i < b.size(); ++i)
    ASSERT_NEAR(u[i], 3.0 / (4.0 * std::sqrt(r[i] * r[i] + 0.25)), 1e-13 * u[i]);
  EXPECT_FALSE(b.has_density());
}

class PlummerDensity : public ::testing::TestWithParam<runtime::KernelType> {};

TEST_P(PlummerDensity, SphDensityMatchesAnalyticInRadialBins) {
  PlummerOptions o;
  o.n = 100000;
  o.seed = 2;
  o.kernel = GetParam();
  const int k = o.neighbours;  // 64
  const auto b = make_plummer(o);
  const std::vector<double> r = radii(b, o.center);
  // Expected ratio rho_SPH / rho_analytic: the Poisson self-term bias (sph_density.h: 1.172 for
  // M4, 1.226 for Wendland C2 at k = 64) times 1/f_t (the truncated mass is redistributed inside
  // r_t).
  const double expected =
      poisson_knn_density_bias(k, o.kernel) / plummer_truncated_fraction(o.truncation);
  // Smoothing bias, leading order: <rho W> - rho = (c_W / 6) h^2 lap(rho), with
  // lap(rho)/rho = (20 s^2 - 15) / (a^2 (1 + s^2)^2), s = r/a, for the Plummer profile; applied
  // per particle with its own h (from -0.5% at the centre to +3% at 3a for N = 1e5, k = 64).
  auto smoothing = [&](double r, double h) {
    const double s = r / o.scale;
    const double lap = (20 * s * s - 15) / (o.scale * o.scale * std::pow(1 + s * s, 2));
    return runtime::kernel_variance(o.kernel) / 6.0 * h * h * lap;
  };
  const double edges[] = {0.2, 0.5, 0.8, 1.2, 1.6, 2.0, 3.0};
  for (int bin = 0; bin + 1 < int(std::size(edges)); ++bin) {
    double sum = 0, sum2 = 0, max_smooth = 0;
    std::size_t count = 0;
    for (std::size_t i = 0; i < b.size(); ++i) {
      if (r[i] < edges[bin] || r[i] >= edges[bin + 1]) continue;
      const double corr = smoothing(r[i], b.h[i]);
      const double q = b.density[i] / plummer_density(o.mass, o.scale, r[i]) / (1 + corr);
      sum += q, sum2 += q * q, max_smooth = std::max(max_smooth, std::abs(corr));
      ++count;
    }
    ASSERT_GT(count, 4000u);
    const double mean = sum / count, sigma1 = std::sqrt(sum2 / count - mean * mean);
    // Noise: one estimate scatters by sigma1 ~ 1/sqrt(k - 3) (13%); estimates of particles that
    // share neighbours are correlated, so count only count/k of them as independent
    // (conservative). The next order of the smoothing expansion and the kNN ball's own
    // distortion by the gradient are bounded by half the leading-order term.
    const double noise = sigma1 * std::sqrt(double(k) / count);
    const double tol = 3.0 * noise + 0.5 * max_smooth * expected;
    EXPECT_NEAR(mean, expected, tol) << "bin [" << edges[bin] << ", " << edges[bin + 1]
                                     << "): sigma1 " << sigma1 << " n " << count;
    std::printf(
        "%s bin [%.1f, %.1f) a: n %zu, <rho/rho_a/(1+smoothing)> %.4f (expected %.4f, "
        "tol %.4f, max smoothing %.4f)\n",
        runtime::kernel_name(o.kernel), edges[bin], edges[bin + 1], count, mean, expected, tol,
        max_smooth);
  }
}

INSTANTIATE_TEST_SUITE_P(Kernels, PlummerDensity,
                         ::testing::Values(runtime::KernelType::CubicSplineM4,
                                           runtime::KernelType::WendlandC2));

TEST(Plummer, SameSeedSameParticlesAnyThreadCount) {
  PlummerOptions o;
  o.n = 6000;
  o.seed = 42;
  const auto a = make_plummer(o);
  formats::ParticleBatch serial;
  tbb::task_arena one(1);
  one.execute([&] { serial = make_plummer(o); });
  EXPECT_EQ(a.x, serial.x);
  EXPECT_EQ(a.y, serial.y);
  EXPECT_EQ(a.z, serial.z);
  EXPECT_EQ(a.h, serial.h);
  EXPECT_EQ(a.density, serial.density);
  o.seed = 43;
  const auto c = make_plummer(o);
  std::size_t same = 0;
  for (std::size_t i = 0; i < c.size(); ++i) same += c.x[i] == a.x[i];
  EXPECT_EQ(same, 0u);
}

TEST(Plummer, RejectsBadOptions) {
  PlummerOptions o;
  o.n = 0;
  EXPECT_THROW(make_plummer(o), std::invalid_argument);
  o.n = 10;
  o.scale = -1;
  EXPECT_THROW(make_plummer(o), std::invalid_argument);
}

}  // namespace
}  // namespace sphstream::gen
