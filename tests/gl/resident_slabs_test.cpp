// Volume-mode frames drawn from parts resident on the GPU, on the full grid
// (runtime/gl/resident_slabs.h) and the adaptive one (resident_bricks.h), against the same
// frames prepared on the host (slab_renderer.h, brick_renderer.h): the same depth range,
// settings, bricks and image up to float rounding, nothing uploaded for a part already resident.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>

#include "formats/snapshot_reader.h"
#include "gl/gl_fixture.h"
#include "gl/resident_fixture.h"
#include "runtime/gl/gpu_node_cache.h"
#include "runtime/stream/frame_pipeline.h"
#include "runtime/stream/frame_source.h"

namespace sphstream::test {
namespace {

using runtime::FrameResult;
using runtime::FrameSource;
using runtime::RenderMode;

std::unique_ptr<FrameSource> snapshot_source(const formats::ParticleBatch& batch) {
  return keyed_snapshot(batch, true);  // m/ρ and the value range
}

// The frame with a GPU node cache (resident), or without one.
FrameResult draw(FrameSource& source, const runtime::Camera& cam, const runtime::RenderSettings& s,
                 bool resident) {
  return draw_frame(source, cam, s, resident ? kResidentCache : 0);
}

runtime::RenderSettings volume_settings(RenderMode mode, double lod_cells,
                                        runtime::GridKind grid = runtime::GridKind::Full) {
  runtime::RenderSettings s;
  s.mode = mode;
  s.grid = grid;
  s.iso_values = {0.02, 0.2};
  s.iso_opacity = 0.6;
  s.log_scale = true;
  s.resample_max_radius_cells = lod_cells;
  return s;
}

// The frame of `source` prepared on the host, drawn with the resident frame's depth range and
// resolved settings: the rendering's differences alone.
FrameResult on_the_host_as(FrameSource& source, const runtime::Camera& cam,
                           const FrameResult& gpu) {
  gl_renderer().set_gpu_cache(0);
  const runtime::ViewTransform view(cam);
  runtime::PreparedFrame p = runtime::prepare_frame({view, gpu.resolved, 0.0, 0.0, "test"},
                                                    source.acquire(view, runtime::Fidelity::Exact));
  p.depth = gpu.depth;
  FrameResult r;
  r.render = gl_renderer().render(p.frame());
  r.depth = p.depth;
  r.resolved = p.settings;
  r.particles_in_view = p.frame().in_view();
  return r;
}

// The resident frame against the host-prepared one: `host` drawn with the same settings,
// `matched` with the resident frame's depth range and resolved settings (on_the_host_as).
// The depth range is the same fit in float: a support's front z − 2h comes out of float
// positions 10⁴-10⁵ from the part's origin, ~1e-3 absolute, so the near plane may differ by a
// few 1e-6 of itself where z − 2h cancels (the cosmological box: 3.3e-6), and every geometric
// slice with it; bound 1e-5 of the near plane, 1e-6 of the far one. The value range is the
// densities' in float. The default absorption (opacity_length.h) is estimated in float: each
// angular bin sums 10²-10³ particles' α V (√N · 6e-8 ≈ 2e-6) and their cloud-in-cell shares
// come from slopes in float (6e-8 of the extent, times 64 bins: ~4e-6 of a share); measured
// 4e-7 relative on the snapshot, 2.8e-6 on the store: bound 1e-5. An image follows its
// absorption about τ_max = 4 times over, and its slices' depths through the field's variation
// across a slice (a 3e-6 shift of the slices changed the box's dvr image by 8e-5), so the
// images are compared at the same depth range and settings.
// Those images differ in
// - positions: view-relative per part in float (an origin's offset in double, then float),
//   against the host's per particle in double, then float: ~1e-7 of the distance;
// - the order of the float sums per vertex, the candidates' order being the work groups';
// - a level of detail chosen differently where a support's cells lie within float rounding of
//   a level's threshold (its interpolation error, a few 1e-3 of its own contribution, for one in
//   10⁵ particles).
// Iso surfaces move by those differences over the field's gradient, so a pixel on a surface's
// silhouette can change by more than the image's norm does.
// Measured: 4e-8-4.9e-7 rel. L2 and 3e-7-5.3e-6 of the peak over the snapshot's views (dvr
// exact and LOD, iso, mixed, the eye inside the sphere where the slices are evenly spaced, the
// box); 2.1e-6 and 6.6e-6 on the store's cut, where either image is 9e-6 from the
// double-precision reference. Bounds 3e-6 and 1e-4 (a surface's silhouette).
void expect_as_on_the_host(const FrameResult& gpu, const FrameResult& host,
                           const FrameResult& matched) {
  ASSERT_TRUE(gpu.render.depth.has_value());
  ASSERT_TRUE(gpu.render.settings.has_value());
  EXPECT_FALSE(host.render.depth.has_value());
  EXPECT_EQ(gpu.particles_in_view, host.particles_in_view);
  const double far = host.depth.z_far;
  EXPECT_NEAR(gpu.depth.z_near, host.depth.z_near, 1e-5 * host.depth.z_near + 1e-6 * far);
  EXPECT_NEAR(gpu.depth.z_far, host.depth.z_far, 1e-6 * far);
  EXPECT_NEAR(gpu.depth.z_uniform, host.depth.z_uniform, 1e-6 * far);
  EXPECT_EQ(gpu.render.stats.grid_slices, host.render.stats.grid_slices);
  const runtime::RenderSettings &a = gpu.resolved, &b = host.resolved;
  EXPECT_NEAR(a.range_min, b.range_min, 1e-6 * std::fabs(b.range_min));
  EXPECT_NEAR(a.range_max, b.range_max, 1e-6 * std::fabs(b.range_max));
  EXPECT_NEAR(a.absorption, b.absorption, 1e-5 * b.absorption);
  EXPECT_NEAR(a.emission, b.emission, 1e-5 * b.emission);
  EXPECT_EQ(a.coverage, b.coverage);
  EXPECT_EQ(a.tf, b.tf);
  EXPECT_GT(gpu.render.stats.particles_resampled, 0u);
  if (a.grid == runtime::GridKind::Adaptive) {  // the same bricks, levels and LOD particles
    const nlohmann::json &ga = gpu.render.stats.extra["grid"],
                         &gb = host.render.stats.extra["grid"];
    EXPECT_EQ(ga["bricks_per_level"], gb["bricks_per_level"]);
    EXPECT_EQ(ga["interpolated_particles"], gb["interpolated_particles"]);
  }
  const ImageDiff d = compare(gpu.render.image, matched.render.image);
  EXPECT_LT(d.rel_l2, 3e-6);
  EXPECT_LT(d.max_rel_peak, 1e-4);
}

// A frame of `source` drawn resident, checked against the host's; returns the resident one.
FrameResult expect_frame_as_on_the_host(FrameSource& source, const runtime::Camera& cam,
                                        const runtime::RenderSettings& s) {
  const FrameResult host = draw(source, cam, s, false);
  const FrameResult gpu = draw(source, cam, s, true);
  const FrameResult matched = on_the_host_as(source, cam, gpu);
  expect_as_on_the_host(gpu, host, matched);
  return gpu;
}

void expect_views_as_on_the_host(runtime::GridKind grid_kind) {
  const auto source = snapshot_source(plummer(20000));
  struct View {
    glm::dvec3 eye, look_at;
    RenderMode mode;
    double lod;
  };
  for (const View& v : {View{{0, 0, 8}, {0, 0, 0}, RenderMode::Dvr, 0.0},
                        View{{0, 0, 8}, {0, 0, 0}, RenderMode::Dvr, 8.0},
                        View{{0.8, 0.3, 2.5}, {1.5, 0, 0}, RenderMode::Iso, 8.0},
                        View{{0, 0, 1.0}, {0, 0, 0}, RenderMode::Mixed, 8.0},
                        View{{0, 0, 0.3}, {0, 0, -1}, RenderMode::Dvr, 2.0}}) {
    SCOPED_TRACE(::testing::Message()
                 << "eye z " << v.eye.z << ", mode " << int(v.mode) << ", LOD " << v.lod);
    const runtime::Camera cam = make_camera(96, 72, v.eye, v.look_at, 50.0);
    const auto s = volume_settings(v.mode, v.lod, grid_kind);
    const FrameResult gpu = expect_frame_as_on_the_host(*source, cam, s);
    if (v.eye.z < 0.5) {
      EXPECT_GT(gpu.depth.z_uniform, 0.0);  // inside: evenly spaced slices near the eye
    }
  }
}

TEST(ResidentSlabs, MatchesTheHostPreparedFrame) {
  expect_views_as_on_the_host(runtime::GridKind::Full);
}

// The adaptive grid: the bricks' levels from the GPU's reach of every particle, the same as the
// host's BrickGrid (bricks per level, interpolated particles), and the image as on the host.
TEST(ResidentBricks, MatchesTheHostPreparedFrame) {
  expect_views_as_on_the_host(runtime::GridKind::Adaptive);
}

// The user's near and far planes, and settings the user gave (range, absorption): as on the host.
TEST(ResidentSlabs, UserDepthAndSettingsAsOnTheHost) {
  const auto source = snapshot_source(plummer(20000));
  runtime::Camera cam = make_camera(96, 96, {0, 0, 2.0}, {0, 0, 0}, 60.0);
  cam.z_near = 1.5;
  cam.z_far = 3.0;
  auto s = volume_settings(RenderMode::Dvr, 8.0);
  s.range_min = 0.01;
  s.range_max = 3.0;
  s.absorption = 0.7;
  const FrameResult gpu = expect_frame_as_on_the_host(*source, cam, s);
  EXPECT_EQ(gpu.depth.z_near, 1.5);
  EXPECT_EQ(gpu.depth.z_far, 3.0);
  EXPECT_EQ(gpu.resolved.absorption, 0.7);
  EXPECT_EQ(gpu.resolved.range_max, 3.0);
  cam.z_near = 3.0;
  cam.z_far = 1.5;
  EXPECT_THROW(draw(*source, cam, s, true), std::invalid_argument);
}

// Without densities the particles carry no volumes w: no coverage, the default range and
// absorption, as for ViewParticles without density.
TEST(ResidentSlabs, WithoutDensitiesAsOnTheHost) {
  runtime::SourceOptions o;
  o.density = false;
  FrameSource source(std::make_shared<const formats::ParticleBatch>(plummer(20000)),
                     formats::SnapshotInfo{}, o);
  const runtime::Camera cam = make_camera(96, 72, {0.5, 0.2, 6.0}, {0, 0, 0}, 45.0);
  for (const RenderMode mode : {RenderMode::Dvr, RenderMode::Iso}) {
    const auto s = volume_settings(mode, 8.0);
    const FrameResult gpu = expect_frame_as_on_the_host(source, cam, s);
    EXPECT_FALSE(gpu.resolved.coverage);
  }
}

// Positions 10⁹ from the origin, the camera with them: the frame at the origin up to float
// rounding (ResidentColumn.PrecisionHoldsAtOffsetsOf1e9 says why; made float as they are, the
// positions would be 64 units apart).
TEST(ResidentSlabs, PrecisionHoldsAtOffsetsOf1e9) {
  FrameResult at_origin, far_away;
  draw_at_origin_and_far_away(96, 72, true, volume_settings(RenderMode::Mixed, 8.0), at_origin,
                              far_away);
  EXPECT_NEAR(far_away.depth.z_near, at_origin.depth.z_near, 1e-6 * at_origin.depth.z_far);
  const ImageDiff d = compare(far_away.render.image, at_origin.render.image);
  EXPECT_LT(d.rel_l2, 3e-6);  // expect_as_on_the_host's bounds
  EXPECT_LT(d.max_rel_peak, 1e-4);
}

// Candidate arrays smaller than the frame's candidates: the slabs in groups, each group's
// candidates placed in turn, the image the one-group frame's.
TEST(ResidentSlabs, SlabGroupsAsOneFrame) {
  const auto source = snapshot_source(plummer(20000));
  const runtime::Camera cam = make_camera(64, 48, {0.3, 0.2, 6.0}, {0, 0, 0}, 45.0);
  auto s = volume_settings(RenderMode::Dvr, 8.0);
  s.slab_slices = 8;
  const FrameResult host = draw(*source, cam, s, false);
  const FrameResult whole = draw(*source, cam, s, true);
  EXPECT_EQ(whole.render.stats.extra["slab_groups"], 1);
  // The renderer's knob back to its default whatever the frame throws.
  auto grouped_draw = [&](std::size_t candidates) {
    gl_renderer().set_slab_candidates(candidates);
    try {
      FrameResult r = draw(*source, cam, s, true);
      gl_renderer().set_slab_candidates(0);
      return r;
    } catch (...) {
      gl_renderer().set_slab_candidates(0);
      throw;
    }
  };
  const FrameResult grouped = grouped_draw(16000);
  EXPECT_GT(grouped.render.stats.extra["slab_groups"].get<int>(), 2);
  expect_as_on_the_host(grouped, host, on_the_host_as(*source, cam, grouped));
  EXPECT_LT(compare(grouped.render.image, whole.render.image).rel_l2, 1e-6);  // sums reordered
  // One slab's candidates past the arrays: refused, naming why.
  try {
    grouped_draw(100);
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("candidates of one slab"), std::string::npos);
  }
}

// A part larger than an arena block (a 1 MiB cache has blocks of 2^16 particles) is drawn from
// its two extents.
TEST(ResidentSlabs, APartLargerThanABlockIsDrawnWhole) {
  const auto source = snapshot_source(plummer(70000));
  const runtime::Camera cam = make_camera(64, 48, {0.3, 0.2, 6.0}, {0, 0, 0}, 45.0);
  const auto s = volume_settings(RenderMode::Dvr, 8.0);
  const FrameResult host = draw(*source, cam, s, false);
  const FrameResult blocks = draw_frame(*source, cam, s, std::uint64_t(1) << 20);
  EXPECT_EQ(blocks.render.stats.extra["gpu_cache"]["uploaded_nodes"], 1);
  EXPECT_EQ(blocks.render.stats.extra["dispatches"], 2 * 4);  // 2 blocks × passes 0, 2, 3, 4
  expect_as_on_the_host(blocks, host, on_the_host_as(*source, cam, blocks));
}

// The real cosmological box, its periodic images a part of their own: the box clips the
// supports on the GPU as on the host.
TEST(ResidentSlabs, PeriodicBoxAsOnTheHost) {
  FrameSource box = cosmological_box(true);
  ASSERT_TRUE(box.periodic_box().enabled());
  const runtime::Camera cam = box_camera(box, 96);
  const auto s = volume_settings(RenderMode::Dvr, 8.0);
  const FrameResult gpu = expect_frame_as_on_the_host(box, cam, s);
  EXPECT_EQ(cache_of(gpu)["uploaded_nodes"], 2);  // the snapshot and its images
}

// The box on the adaptive grid.
TEST(ResidentBricks, PeriodicBoxAsOnTheHost) {
  FrameSource box = cosmological_box(true);
  const runtime::Camera cam = box_camera(box, 96);
  expect_frame_as_on_the_host(box, cam,
                              volume_settings(RenderMode::Mixed, 8.0, runtime::GridKind::Adaptive));
}

// Entries past the arrays: refused, naming why.
TEST(ResidentBricks, EntriesPastTheArraysAreRefused) {
  const auto source = snapshot_source(plummer(20000));
  gl_renderer().set_slab_candidates(100);
  try {
    draw(*source, make_camera(64, 64),
         volume_settings(RenderMode::Dvr, 8.0, runtime::GridKind::Adaptive), true);
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("exceed the candidate arrays"), std::string::npos);
  }
  gl_renderer().set_slab_candidates(0);
}

// Nothing in view: a blank image, the depth range empty.
TEST(ResidentSlabs, EmptyFrustumGivesABlankImage) {
  const auto source = snapshot_source(plummer(20000));
  const FrameResult gpu = draw(*source, make_camera(64, 64, {0, 0, 8}, {0, 0, 20}),
                               volume_settings(RenderMode::Dvr, 8.0), true);
  EXPECT_EQ(gpu.particles_in_view, 0u);
  EXPECT_TRUE(gpu.depth.empty);
  for (const float v : gpu.render.image.pixels) ASSERT_EQ(v, 0.0f);
}

// A store's fly-through in dvr, on either grid: the same view again uploads nothing and finds
// every node resident; a turned view uploads only the nodes new to it; each frame is the
// host-prepared one.
class ResidentVolumeStore : public ResidentStoreTest {
 protected:
  static void fly_over_the_store(runtime::GridKind grid) {
    const auto src = source(true);
    const auto s = volume_settings(RenderMode::Dvr, 8.0, grid);
    gl_renderer().set_gpu_cache(kResidentCache);
    const FrameResult first = frame(*src, 0.0, 96, s);
    const std::uint64_t nodes = cache_of(first)["uploaded_nodes"];
    ASSERT_GT(nodes, 20u);
    EXPECT_EQ(cache_of(first)["hits"], 0);
    const FrameResult again = frame(*src, 0.0, 96, s);
    EXPECT_EQ(cache_of(again)["uploaded_bytes"], 0);
    EXPECT_EQ(cache_of(again)["hits"], nodes);
    EXPECT_LT(compare(again.render.image, first.render.image).rel_l2, 1e-6);  // sums reordered
    const FrameResult turned = frame(*src, 0.3, 96, s);
    EXPECT_GT(cache_of(turned)["hits"].get<std::uint64_t>(), 0u);
    EXPECT_LT(cache_of(turned)["uploaded_nodes"].get<std::uint64_t>(), nodes);
    gl_renderer().set_gpu_cache(0);
    expect_as_on_the_host(turned, frame(*src, 0.3, 96, s),
                          on_the_host_as(*src, camera(0.3, 96), turned));
  }
};

TEST_F(ResidentVolumeStore, AFrameUploadsOnlyTheNodesNewToIt) {
  for (const auto grid : {runtime::GridKind::Full, runtime::GridKind::Adaptive}) {
    SCOPED_TRACE(::testing::Message() << "grid " << int(grid));
    fly_over_the_store(grid);
  }
}

}  // namespace
}  // namespace sphstream::test
