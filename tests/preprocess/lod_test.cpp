// The LOD merge: a hand-computed two-particle merge, the conservation laws per node of a built
// store against the original particles of its subtree, and the displacement error measure.
#include <gtest/gtest.h>

#include <cmath>

#include "formats/store_reader.h"
#include "particles_fixture.h"
#include "preprocess/lod_merge.h"
#include "runtime/core/kernel.h"
#include "store_build_fixture.h"

namespace sphstream {
namespace {

TEST(LodMerge, KernelVarianceAgreesWithRuntimeKernel) {
  EXPECT_EQ(preprocess::kernel_variance_of("m4"),
            runtime::kernel_variance(runtime::KernelType::CubicSplineM4));
  EXPECT_EQ(preprocess::kernel_variance_of("wendland2"),
            runtime::kernel_variance(runtime::KernelType::WendlandC2));
  EXPECT_THROW(preprocess::kernel_variance_of("gauss"), std::invalid_argument);
}

preprocess::NodeParticles two_particles() {
  preprocess::NodeParticles n;
  n.p.x = {0.0, 0.4};
  n.p.y = {0.0, 0.0};
  n.p.z = {0.0, 0.0};
  n.p.h = {0.1, 0.2};
  n.p.mass = {1.0, 3.0};
  n.p.density = {2.0, 1.0};
  n.p.fields["u"] = {10.0, 2.0};
  n.spread = {0.0, 0.0};
  return n;
}

TEST(LodMerge, TwoParticlesByHand) {
  const preprocess::NodeParticles in = two_particles();
  const auto out = preprocess::merge_representatives({&in}, {-0.5, -0.5, -0.5}, 1.0,
                                                     {.grid = 1, .kernel_variance = 0.9});
  ASSERT_EQ(out.size(), 1u);
  // m = 4, x = (1*0 + 3*0.4)/4 = 0.3, m/rho = 1/2 + 3/1 = 3.5, u = (10 + 6)/4 = 4,
  // 0.9 h^2 = (1 (0.09 + 0.9*0.01) + 3 (0.01 + 0.9*0.04)) / 4 = 0.05925,
  // S = 1*0.09 + 3*0.01 = 0.12, D = sqrt(0.12 / 4).
  EXPECT_DOUBLE_EQ(out.p.mass[0], 4.0);
  EXPECT_NEAR(out.p.x[0], 0.3, 1e-15);
  EXPECT_NEAR(out.p.y[0], 0.0, 1e-15);
  EXPECT_DOUBLE_EQ(out.p.density[0], 4.0 / 3.5);
  EXPECT_DOUBLE_EQ(out.p.fields.at("u")[0], 4.0);
  EXPECT_NEAR(out.p.h[0], std::sqrt(0.05925 / 0.9), 1e-15);
  EXPECT_NEAR(out.spread[0], 0.12, 1e-15);
  EXPECT_NEAR(preprocess::displacement(out), std::sqrt(0.03), 1e-15);

  // A 2-cell grid separates them: the representatives are the particles themselves.
  const auto apart = preprocess::merge_representatives({&in}, {0.0, 0.0, 0.0}, 0.6,
                                                       {.grid = 2, .kernel_variance = 0.9});
  ASSERT_EQ(apart.size(), 2u);
  EXPECT_DOUBLE_EQ(apart.p.h[1], 0.2);
  EXPECT_NEAR(preprocess::displacement(apart), 0.0, 1e-15);  // rounding of x - lo only
}

struct Moments {
  double m = 0, vol = 0, com[3] = {0, 0, 0}, second = 0, mu = 0, mu_abs = 0;
};
// Mass, volume Σ m/ρ, centre of mass, second moment Σ m (|x - c|² + c_W h²) about c, and the
// mass-weighted field Σ m u.
Moments moments(const formats::ParticleBatch& p, double cw, const double* c) {
  Moments s;
  const auto& u = p.fields.at("InternalEnergy");
  for (std::size_t i = 0; i < p.size(); ++i) {
    s.m += p.mass[i];
    s.vol += p.mass[i] / p.density[i];
    s.com[0] += p.mass[i] * p.x[i];
    s.com[1] += p.mass[i] * p.y[i];
    s.com[2] += p.mass[i] * p.z[i];
    s.mu += p.mass[i] * u[i];
    s.mu_abs += p.mass[i] * std::fabs(u[i]);
    if (c) {
      const double dx = p.x[i] - c[0], dy = p.y[i] - c[1], dz = p.z[i] - c[2];
      s.second += p.mass[i] * (dx * dx + dy * dy + dz * dz + cw * p.h[i] * p.h[i]);
    }
  }
  for (double& v : s.com) v /= s.m;
  return s;
}

TEST(LodMerge, ConservationLawsPerNodeAgainstSubtreeOriginals) {
  test::ScratchDir dir;
  const formats::ParticleBatch p = test::make_particles({.n = 30000, .seed = 11});
  preprocess::PreprocessConfig cfg;
  cfg.tree.leaf_capacity = 256;
  cfg.tree.merge.grid = 4;
  cfg.lossless = true;  // float64 frames: the merge's own arithmetic is what is tested
  test::build_from_batch(p, dir.file("s.store"), cfg);
  formats::StoreReader store(dir.file("s.store"));
  const double cw = store.header().kernel_variance;
  int inner = 0;
  for (std::uint32_t i = 0; i < store.nodes().size(); ++i) {
    const formats::NodeRecord& r = store.nodes()[i];
    if (r.leaf()) continue;
    ++inner;
    const formats::ParticleBatch reps = store.read_node(i);
    const formats::ParticleBatch orig = test::subtree_originals(store, i);
    ASSERT_EQ(orig.size(), r.subtree_count);
    const Moments o0 = moments(orig, cw, nullptr);
    const Moments o = moments(orig, cw, o0.com), q = moments(reps, cw, o0.com);
    // Tolerances: the store is lossless here, so only double rounding separates the two sides:
    // sums over <= 3e4 terms in different orders, ~1e-16 relative per operation, well below
    // 1e-11 relative (the second moment subtracts positions ~1 to get spreads ~1e-2: 1e-9).
    const double side = r.hi[0] - r.lo[0];
    EXPECT_NEAR(q.m, o.m, 1e-11 * o.m) << "node " << i;
    EXPECT_NEAR(r.mass, o.m, 1e-11 * o.m) << "node " << i;
    EXPECT_NEAR(q.vol, o.vol, 1e-11 * o.vol) << "node " << i;
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(q.com[a], o.com[a], 1e-11 * side) << "node " << i;
    EXPECT_NEAR(q.second, o.second, 1e-9 * o.second) << "node " << i;
    EXPECT_NEAR(q.mu, o.mu, 1e-11 * o.mu_abs) << "node " << i;
    // The error measure: Σ_r m_r c_W h_r² = Σ_o m_o c_W h_o² + M D² (the h of a representative
    // carries its originals' spread), and D <= sqrt(c_W) * scale.
    double hr = 0, ho = 0;
    for (std::size_t k = 0; k < reps.size(); ++k) hr += reps.mass[k] * cw * reps.h[k] * reps.h[k];
    for (std::size_t k = 0; k < orig.size(); ++k) ho += orig.mass[k] * cw * orig.h[k] * orig.h[k];
    EXPECT_NEAR(hr, ho + o.m * r.displacement * r.displacement, 1e-9 * hr) << "node " << i;
    EXPECT_GT(r.displacement, 0.0);
    EXPECT_LE(r.displacement, std::sqrt(cw) * r.scale);
    EXPECT_LE(reps.size(), 64u);  // at most G³ representatives
  }
  EXPECT_GT(inner, 10);
}

}  // namespace
}  // namespace sphstream
