// The data-adaptive grid (brick_grid.h) and its double-precision reference
// (reference_adaptive.cpp): brick levels against the rule, conservative brick lists (no support
// reaches a brick it is not listed for, empty bricks included), continuity across seams, and the
// full-resolution limit.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <tuple>

#include "runtime/core/brick_grid.h"
#include "runtime/core/compositing.h"
#include "runtime/reference/column_field.h"
#include "runtime/reference/reference_renderer.h"
#include "scene_fixture.h"

namespace sphstream::runtime {
namespace {

// A deep ball of particles (z from 4.5 to 7.5, h 0.12–0.2, so levels fall with depth as the
// cells grow) beside a small dense one (h 0.02–0.05), seen from the eye along +z with empty
// space around them: bricks take several levels, with seams of every kind between them.
ViewParticles two_balls() {
  ViewParticles p = test::random_ball(700, -0.3, 0.1, 6.0, 1.5, 0.12, 0.2, true, 11);
  const ViewParticles q = test::random_ball(300, 1.3, -0.9, 4.0, 0.3, 0.02, 0.05, true, 12);
  for (std::size_t n = 0; n < q.size(); ++n)
    test::add_particle(p, q.x[n], q.y[n], q.z[n], q.h[n], q.q[n], q.w[n]);
  return p;
}

struct Scene {
  ViewTransform view{test::axis_camera(128, 96, 0.35)};
  ViewParticles p = two_balls();
  DepthRange depth = fit_depth_range(p);
  RenderSettings settings;
  Scene() {
    settings.mode = RenderMode::Dvr;
    settings.log_scale = true;
    settings.range_min = 0.05;
    settings.range_max = 50.0;
    settings.absorption = settings.emission = 0.5;
    settings.grid = GridKind::Adaptive;
    settings.grid_cell_factor = 1.0;  // coarser than the default: more levels and seams
  }
  Frame frame() const { return {view, p, depth, settings}; }
};

TEST(BrickGrid, LevelsFollowTheRuleAndListsAreConservative) {
  const Scene sc;
  const PerspectiveGrid grid(sc.view, sc.depth.z_near, sc.depth.z_far);
  const std::vector<double> h = widened_smoothing(sc.p, grid.kappa(), 1.0);
  const double c = 1.0;
  const BrickGrid bg(grid, sc.p, h, 32, {c, BrickGrid::kMaxLevel});
  ASSERT_EQ(bg.slab_slices(), 32);
  ASSERT_GE((bg.slabs()) * 32, grid.slices() - 1);
  const auto per_level = bg.bricks_per_level();
  int levels_used = 0;
  for (auto n : per_level) levels_used += n > 0;
  EXPECT_GE(levels_used, 2) << "the scene must exercise several levels";
  EXPECT_GT(bg.empty_bricks(), 0u);
  // Level rule: 2^L cell <= c h_min, and L is the largest such unless capped by the brick in
  // front of it (levels never grow behind a non-empty brick).
  for (int s = 0; s < bg.slabs(); ++s)
    for (int ty = 0; ty < bg.tiles_y(); ++ty)
      for (int tx = 0; tx < bg.tiles_x(); ++tx) {
        const int L = bg.level(tx, ty, s);
        if (L == BrickGrid::kEmpty) continue;
        const double k_end = std::min(double((s + 1) * 32), double(grid.slices() - 1));
        const double cell =
            std::max(grid.kappa() * grid.slice_depth(k_end), grid.depth_derivative(k_end));
        const double hm = bg.brick_h_min(tx, ty, s);
        EXPECT_LE(double(1 << L) * cell, c * hm * (1 + 1e-12) + (L == 0 ? 1e300 : 0.0));
        const int front = s > 0 ? bg.level(tx, ty, s - 1) : BrickGrid::kEmpty;
        if (front != BrickGrid::kEmpty) {
          EXPECT_LE(L, front);
        }
        const bool capped = front != BrickGrid::kEmpty && L == front;
        if (L < BrickGrid::kMaxLevel && !capped) {
          EXPECT_GT(double(2 << L) * cell, c * hm);
        }
      }
  // Brute force: every vertex of the padded grid inside a particle's support lies in bricks
  // whose h_min is at most that particle's h, and which list it.
  for (std::size_t n = 0; n < sc.p.size(); ++n) {
    const glm::dvec3 x{sc.p.x[n], sc.p.y[n], sc.p.z[n]};
    const double r = kKernelSupport * h[n];
    // The support's index box (the scene lies well in front of the eye, z − r > 3).
    ASSERT_GT(x.z - r, 1.0);
    const glm::dvec3 c = grid.index_of(x);
    const double span = r / (grid.kappa() * (x.z - r)) + 2.0;
    const int i0 = std::max(0, int(c.x - span)),
              i1 = std::min(bg.padded_columns() - 1, int(c.x + span));
    const int j0 = std::max(0, int(c.y - span)),
              j1 = std::min(bg.padded_rows() - 1, int(c.y + span));
    const int k0 = std::max(0, int(std::floor(grid.slice_of_depth(x.z - r))));
    const int k1 = std::min(bg.slabs() * 32, int(std::ceil(grid.slice_of_depth(x.z + r))));
    for (int k = k0; k <= k1; ++k)
      for (int j = j0; j <= j1; ++j)
        for (int i = i0; i <= i1; ++i) {
          if (glm::length(grid.vertex(i, j, k) - x) >= r) continue;
          const int tx = std::min(i / 16, bg.tiles_x() - 1),
                    ty = std::min(j / 16, bg.tiles_y() - 1);
          const int s = std::min(k / 32, bg.slabs() - 1);
          ASSERT_LE(bg.brick_h_min(tx, ty, s), float(h[n]))
              << n << " at " << i << "," << j << "," << k;
          const int t = ty * bg.tiles_x() + tx;
          ASSERT_TRUE(std::binary_search(bg.begin(t), bg.end(t), std::uint32_t(n)));
          ASSERT_TRUE(bg.slab_lo(std::uint32_t(n)) <= s && s <= bg.slab_hi(std::uint32_t(n)));
        }
  }
}

// At a cell factor so small that every brick is at level 0, the adaptive grid is the full grid:
// the same vertices summed in the same particle order, the same segments (empty bricks, skipped,
// contribute nothing under a transfer function transparent at 0). Only the order of the
// compositing sums differs: 1e-12.
TEST(BrickGrid, LevelZeroEverywhereIsTheFullGrid) {
  for (const bool normalize : {false, true}) {
    Scene sc;
    sc.settings.field.normalize = normalize;
    sc.settings.grid_cell_factor = 1e-9;
    sc.settings.resample_max_radius_cells = 0.0;  // no interpolated particles either
    const RenderResult a = ReferenceRenderer().render(sc.frame());
    sc.settings.grid = GridKind::Full;
    const RenderResult f = ReferenceRenderer().render(sc.frame());
    const auto per_level = a.stats.extra["grid"]["bricks_per_level"];
    EXPECT_EQ(per_level[1].get<int>() + per_level[2].get<int>() + per_level[3].get<int>(), 0);
    double diff = 0.0, norm = 0.0;
    for (std::size_t n = 0; n < a.image.pixels.size(); ++n) {
      diff += std::pow(double(a.image.pixels[n]) - f.image.pixels[n], 2);
      norm += std::pow(double(f.image.pixels[n]), 2);
    }
    ASSERT_GT(norm, 1.0);
    EXPECT_LT(std::sqrt(diff / norm), 1e-6) << "normalize " << normalize;  // float images
  }
}

// The field is continuous across every kind of seam: lateral seams between bricks of different
// levels (hanging vertices take the coarser face's value) and depth seams (the near face takes
// the far face of the brick in front). Points ε = 1e-7 index units either side of a seam differ
// by about ε·|∇F| ~ 1e-7 of the peak; an unstitched seam would differ by the coarse level's
// interpolation error, ~1e-2 here.
// The raw field (num): the normalised one, num/den, jumps at the edge of a lone particle's
// support on any grid (q/w where den > 0, 0 where den = 0).
TEST(BrickGrid, FieldIsContinuousAcrossSeams) {
  Scene sc;
  const PerspectiveGrid grid(sc.view, sc.depth.z_near, sc.depth.z_far);
  const BrickGrid bg(grid, sc.p, widened_smoothing(sc.p, grid.kappa(), 1.0), 32,
                     {sc.settings.grid_cell_factor, BrickGrid::kMaxLevel});
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<glm::dvec3> minus, plus;
  int mixed = 0, mixed_depth = 0;
  const double eps = 1e-7;
  for (int trial = 0; trial < 4000; ++trial) {
    const int s = int(u(rng) * bg.slabs());
    double i = u(rng) * (bg.padded_columns() - 1), j = u(rng) * (bg.padded_rows() - 1);
    double k = (s + u(rng)) * 32;
    glm::dvec3 d{0, 0, 0};
    const int kind = trial % 3;
    if (kind == 0) i = 16.0 * (1 + int(u(rng) * (bg.tiles_x() - 1))), d.x = eps;
    if (kind == 1) j = 16.0 * (1 + int(u(rng) * (bg.tiles_y() - 1))), d.y = eps;
    if (kind == 2) {
      if (s == 0) continue;
      k = 32.0 * s, d.z = eps;
    }
    const glm::dvec3 a = glm::dvec3(i, j, k) - d, b = glm::dvec3(i, j, k) + d;
    const int la = bg.level(std::min(int(a.x) / 16, bg.tiles_x() - 1),
                            std::min(int(a.y) / 16, bg.tiles_y() - 1), int(a.z) / 32);
    const int lb = bg.level(std::min(int(b.x) / 16, bg.tiles_x() - 1),
                            std::min(int(b.y) / 16, bg.tiles_y() - 1),
                            std::min(int(b.z) / 32, bg.slabs() - 1));
    if (la == lb || la == BrickGrid::kEmpty || lb == BrickGrid::kEmpty) continue;
    ++mixed;
    mixed_depth += kind == 2;
    minus.push_back(a);
    plus.push_back(b);
  }
  ASSERT_GT(mixed, 100) << "too few seams between levels";
  ASSERT_GT(mixed_depth, 30) << "too few depth seams between levels";
  const std::vector<double> fa = reference_adaptive_field(sc.frame(), minus);
  const std::vector<double> fb = reference_adaptive_field(sc.frame(), plus);
  // The field's scale: its value at the ball's centre.
  const glm::dvec3 centre = grid.index_of({-0.3, 0.1, 6.0});
  const double peak = reference_adaptive_field(sc.frame(), {centre})[0];
  ASSERT_GT(peak, 1.0);
  double worst = 0.0, worst_depth = 0.0;
  for (std::size_t n = 0; n < fa.size(); ++n) {
    const double d = std::fabs(fa[n] - fb[n]);
    worst = std::max(worst, d);
    if (plus[n].z != minus[n].z) worst_depth = std::max(worst_depth, d);
  }
  EXPECT_LT(worst, 1e-6 * peak);
  EXPECT_LT(worst_depth, 1e-6 * peak);
  for (std::size_t n = 0; n < fa.size(); ++n)
    ASSERT_NEAR(fa[n], fb[n], 1e-6 * peak)
        << "seam at " << minus[n].x << "," << minus[n].y << "," << minus[n].z + 1e-7;
}

}  // namespace
}  // namespace sphstream::runtime

namespace sphstream::runtime {
namespace {

// Large images: the slab (and, below 16 slices, the coarsest level) shrinks until one slab's
// lattices fit the SSBO size every GL 4.5 implementation supports.
TEST(BrickGrid, LargeImagesShrinkTheSlabToFitOneBuffer) {
  ViewParticles p;
  test::add_particle(p, 0.0, 0.0, 5.0, 0.3, 1.0);
  const DepthRange depth = fit_depth_range(p);
  for (const auto& [w, h, slices, level] :
       {std::tuple{640, 360, 32, 4}, {1024, 1024, 16, 4}, {2048, 1536, 4, 2}}) {
    const ViewTransform view(test::axis_camera(w, h, 0.35));
    const PerspectiveGrid grid(view, depth.z_near, depth.z_far);
    const BrickGrid bg(grid, p, widened_smoothing(p, grid.kappa(), 1.0), 32, {});
    EXPECT_EQ(bg.slab_slices(), slices) << w << "x" << h;
    EXPECT_EQ(bg.max_level(), level) << w << "x" << h;
    std::size_t floats = 0;
    for (int L = 0; L <= bg.max_level(); ++L)
      floats += std::size_t((16 * bg.tiles_x() >> L) + 1) * ((16 * bg.tiles_y() >> L) + 1) *
                ((bg.slab_slices() >> bg.depth_level(L)) + 1);
    EXPECT_LE(floats * sizeof(float), BrickGrid::kSlabBytes);
  }
}

}  // namespace
}  // namespace sphstream::runtime
