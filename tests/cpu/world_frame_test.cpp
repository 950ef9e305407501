// Column frames read straight from their batches (WorldParticles: runtime/core/world_particles.h)
// against the same frames through the ViewParticles copy, which every other renderer reads: the
// same depth range, the same particles in view and the same image, bit for bit (both make each
// particle's view-space double position by the same transform and splat it alike), on a
// Plummer sphere partly outside the frustum, on the real GADGET box wrapped and clipped to its
// periodic box, and on its tiled copies; and the world frame only where it applies.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <numeric>
#include <string>

#include "gl/gl_fixture.h"
#include "runtime/cpu/cpu_column.h"
#include "runtime/cpu/cpu_renderer.h"
#include "runtime/stream/frame_pipeline.h"
#include "runtime/stream/frame_source.h"

namespace sphstream::test {
namespace {

using runtime::FrameRequest;
using runtime::FrameSource;
using runtime::SourceFrame;
using runtime::SourceOptions;

const std::string kBox = std::string(SPHSTREAM_SHARED_DATA) + "/gadget2-lcdm-gas-z0.hdf5";

double total(const runtime::Image& image) {
  return std::accumulate(image.pixels.begin(), image.pixels.end(), 0.0);
}

// Renders `source` both ways and compares; returns the particles in view.
std::size_t expect_same_frame(const FrameRequest& request, const SourceFrame& source) {
  const PreparedFrame world = runtime::prepare_frame(request, source, true);
  const PreparedFrame copy = runtime::prepare_frame(request, source, false);
  EXPECT_TRUE(world.world.has_value());
  EXPECT_FALSE(copy.world.has_value());
  EXPECT_EQ(world.particles.size(), 0u);
  EXPECT_EQ(world.frame().in_view(), copy.particles.size());
  EXPECT_EQ(world.depth.z_near, copy.depth.z_near);
  EXPECT_EQ(world.depth.z_far, copy.depth.z_far);
  EXPECT_EQ(world.depth.empty, copy.depth.empty);
  EXPECT_EQ(world.frame().clip().enabled, copy.particles.clip.enabled);
  const runtime::RenderResult a = runtime::cpu::CpuRenderer().render(world.frame());
  const runtime::RenderResult b = runtime::cpu::CpuRenderer().render(copy.frame());
  EXPECT_GT(total(b.image), 0.0);  // not two blank images
  EXPECT_EQ(a.image.pixels, b.image.pixels);
  EXPECT_EQ(a.stats.particle_pixel_pairs, b.stats.particle_pixel_pairs);
  EXPECT_EQ(a.stats.particles_in_view, b.stats.particles_in_view);
  return copy.particles.size();
}

SourceFrame acquire(FrameSource& source, const runtime::Camera& cam) {
  return source.acquire(runtime::ViewTransform(cam), runtime::Fidelity::Exact);
}

TEST(WorldFrame, PlummerPartlyInViewEqualsTheCopy) {
  const auto batch = std::make_shared<const formats::ParticleBatch>(plummer(20000));
  FrameSource source(batch, formats::SnapshotInfo{}, SourceOptions{});
  // Off-centre and close: part of the sphere is outside the frustum, some supports hold the eye.
  const runtime::Camera cam = make_camera(96, 64, {0.8, 0.3, 2.5}, {1.5, 0.0, 0.0}, 50.0);
  for (const double lod : {0.0, 3.0}) {
    const FrameRequest request{runtime::ViewTransform(cam), column_settings(lod), 0.0, 0.0, "p"};
    const std::size_t in_view = expect_same_frame(request, acquire(source, cam));
    EXPECT_LT(in_view, batch->size());
    EXPECT_GT(2 * in_view, batch->size());
  }
}

TEST(WorldFrame, PeriodicBoxClipEqualsTheCopy) {
  FrameSource source({kBox}, SourceOptions{});
  const runtime::PeriodicBox& box = source.periodic_box();
  ASSERT_TRUE(box.enabled());
  // Outside the box, a corner on: supports cut by its faces take level 0 and the partial
  // integrals, and the images wrapped around it are part of the frame.
  const runtime::Camera cam = make_camera(80, 80, box.lo + glm::dvec3(1.3, 1.1, 1.6) * box.size,
                                          box.lo + glm::dvec3(0.5) * box.size, 45.0);
  const SourceFrame frame = acquire(source, cam);
  ASSERT_GT(frame.periodic_images, 0u);
  const FrameRequest request{runtime::ViewTransform(cam), column_settings(4.0), 0.0, 0.0, "box"};
  expect_same_frame(request, frame);
}

TEST(WorldFrame, TiledCopiesEqualTheCopy) {
  SourceOptions tile;
  tile.tile = true;
  FrameSource source({kBox}, tile);
  const runtime::PeriodicBox& box = source.periodic_box();
  const runtime::Camera cam = make_camera(64, 64, box.lo + glm::dvec3(0.5, 0.5, 2.0) * box.size,
                                          box.lo + glm::dvec3(0.5) * box.size, 30.0);
  SourceFrame frame = acquire(source, cam);
  ASSERT_GT(frame.shifts.size(), 1u);
  const FrameRequest request{runtime::ViewTransform(cam), column_settings(4.0), 0.0, 0.0, "box"};
  // The copies in view only (the far ones would be mostly culled: the world frame declines).
  SourceFrame near = frame;
  near.batches.clear();
  near.shifts.clear();
  for (std::size_t k = 0; k < frame.shifts.size(); ++k)
    if (std::abs(frame.shifts[k].x) + std::abs(frame.shifts[k].y) < 0.5 * box.size &&
        frame.shifts[k].z <= 0.0) {
      near.batches.push_back(frame.batches[k]);
      near.shifts.push_back(frame.shifts[k]);
    }
  ASSERT_GT(near.shifts.size(), 1u);
  expect_same_frame(request, near);
  // All copies, most of them outside the frustum: the copy is the smaller frame, and is taken.
  EXPECT_FALSE(runtime::prepare_frame(request, frame, true).world.has_value());
}

TEST(WorldFrame, OnlyWhereItApplies) {
  const auto batch = std::make_shared<const formats::ParticleBatch>(plummer(5000));
  FrameSource source(batch, formats::SnapshotInfo{}, SourceOptions{});
  const runtime::Camera cam = make_camera(32, 32);
  const SourceFrame frame = acquire(source, cam);
  runtime::RenderSettings s = column_settings(0.0);
  s.field.normalize = true;  // needs m/ρ
  EXPECT_FALSE(runtime::prepare_frame({runtime::ViewTransform(cam), s, 0.0, 0.0, "p"}, frame, true)
                   .world.has_value());
  // Looking away from the sphere: nearly nothing in view.
  const runtime::Camera away = make_camera(32, 32, {0.0, 0.0, 8.0}, {0.0, 0.0, 20.0});
  EXPECT_FALSE(
      runtime::prepare_frame({runtime::ViewTransform(away), column_settings(0.0), 0.0, 0.0, "p"},
                             acquire(source, away), true)
          .world.has_value());
  // The renderers that read world frames say so for the column mode only.
  runtime::cpu::CpuRenderer cpu;
  EXPECT_TRUE(cpu.reads_world(column_settings(0.0)));
  EXPECT_FALSE(cpu.reads_world(adaptive_settings(runtime::RenderMode::Dvr)));
}

// The depth range of WorldParticles, with the evenly spaced slices' z_uniform that the volume
// modes ask for, equals the ViewParticles one from inside the sphere.
TEST(WorldFrame, DepthRangeEqualsTheCopys) {
  const formats::ParticleBatch& batch = plummer(20000);
  const runtime::ViewTransform view(make_camera(64, 64, {0.2, 0.1, 0.5}, {0.0, 0.0, -3.0}));
  const formats::ParticleBatch* parts[] = {&batch};
  runtime::WorldParticles world(parts, view);
  const runtime::ViewParticles copy = runtime::make_view_particles(batch, view, {}, "p");
  const double kappa = view.pixel_angle();
  const runtime::DepthRange a = runtime::fit_depth_range(world, 1e-6, kappa, 0.5);
  const runtime::DepthRange b = runtime::fit_depth_range(copy, 1e-6, kappa, 0.5);
  EXPECT_EQ(world.in_view, copy.size());
  EXPECT_EQ(a.z_near, b.z_near);
  EXPECT_EQ(a.z_far, b.z_far);
  EXPECT_GT(b.z_uniform, 0.0);  // supports hold the eye
  EXPECT_EQ(a.z_uniform, b.z_uniform);
  EXPECT_EQ(runtime::fit_depth_range(world, 1e-6, kappa, 0.5, false).z_uniform, 0.0);
}

// The cpu column renderer prepares and splats a frame in parts of kColumnPart particles
// (cpu_column.h). In parts the image is the one-part image up to the order of each pixel's float
// sums: a pixel adds at most a few thousand terms of one sign, each rounded to 2^-24 relative, so
// reordering moves it by well under 1e-5 of its value (measured: 1.7e-7 rel. L2 at 4·10⁶
// particles in 16 parts). The integer figures do not depend on the parts at all. Parts cut
// through chunks, parts and culled particles: a Plummer sphere partly in view (world frame and
// copy, exact and LOD), and the periodic box's clipped supports.
void expect_parts_add_up(const runtime::Frame& frame) {
  const std::size_t n = runtime::column_particles(frame);
  runtime::RenderStats one_stats;
  const runtime::Image one = runtime::cpu::render_column(frame, one_stats, n);
  ASSERT_EQ(one_stats.extra["prepare_parts"], 1);
  ASSERT_GT(total(one), 0.0);
  const float peak = *std::max_element(one.pixels.begin(), one.pixels.end());
  for (const std::size_t part : {std::size_t(997), std::size_t(4096)}) {
    runtime::RenderStats stats;
    const runtime::Image parts = runtime::cpu::render_column(frame, stats, part);
    EXPECT_EQ(stats.extra["prepare_parts"], (n + part - 1) / part);
    EXPECT_EQ(stats.particle_pixel_pairs, one_stats.particle_pixel_pairs);
    EXPECT_EQ(stats.extra["splat_levels"], one_stats.extra["splat_levels"]);
    EXPECT_EQ(stats.extra["splats_clipped"], one_stats.extra["splats_clipped"]);
    ASSERT_EQ(parts.pixels.size(), one.pixels.size());
    double diff2 = 0.0, ref2 = 0.0;
    for (std::size_t k = 0; k < one.pixels.size(); ++k) {
      const double d = double(parts.pixels[k]) - one.pixels[k];
      EXPECT_LE(std::abs(d), 1e-5 * std::abs(one.pixels[k]) + 1e-7 * peak) << "pixel " << k;
      diff2 += d * d;
      ref2 += double(one.pixels[k]) * one.pixels[k];
    }
    EXPECT_LT(std::sqrt(diff2 / ref2), 1e-6);
    EXPECT_GT(diff2, 0.0);  // the sums were reordered: the parts were really made
  }
}

TEST(CpuColumnParts, PartsAddUpToTheWholeFrame) {
  const auto batch = std::make_shared<const formats::ParticleBatch>(plummer(20000));
  FrameSource source(batch, formats::SnapshotInfo{}, SourceOptions{});
  const runtime::Camera cam = make_camera(96, 64, {0.8, 0.3, 2.5}, {1.5, 0.0, 0.0}, 50.0);
  for (const double lod : {0.0, 3.0}) {
    const FrameRequest request{runtime::ViewTransform(cam), column_settings(lod), 0.0, 0.0, "p"};
    for (const bool world : {true, false}) {
      const PreparedFrame frame = runtime::prepare_frame(request, acquire(source, cam), world);
      ASSERT_EQ(frame.world.has_value(), world);
      expect_parts_add_up(frame.frame());
    }
  }
}

TEST(CpuColumnParts, ClippedSupportsAddUp) {
  FrameSource source({kBox}, SourceOptions{});
  const runtime::PeriodicBox& box = source.periodic_box();
  const runtime::Camera cam = make_camera(80, 80, box.lo + glm::dvec3(1.3, 1.1, 1.6) * box.size,
                                          box.lo + glm::dvec3(0.5) * box.size, 45.0);
  const FrameRequest request{runtime::ViewTransform(cam), column_settings(4.0), 0.0, 0.0, "box"};
  const PreparedFrame frame = runtime::prepare_frame(request, acquire(source, cam), true);
  runtime::RenderStats stats;
  runtime::cpu::render_column(frame.frame(), stats);
  ASSERT_GT(stats.extra["splats_clipped"], 0);
  expect_parts_add_up(frame.frame());
}

}  // namespace
}  // namespace sphstream::test
