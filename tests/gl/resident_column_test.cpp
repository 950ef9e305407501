// Column frames drawn from parts resident on the GPU (runtime/gl/resident_column.h,
// gpu_node_cache.h) against the same frames prepared on the host (column_splatter.h) and the
// exact reference: the same image up to the float footprints, the same depth range up to float,
// nothing uploaded for a part already resident, least recently used parts out first, and
// precision kept at offsets of 10⁹ from the world origin.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>

#include "formats/snapshot_reader.h"
#include "gl/gl_fixture.h"
#include "gl/resident_fixture.h"
#include "runtime/gl/gpu_node_cache.h"
#include "runtime/reference/reference_renderer.h"
#include "runtime/stream/frame_pipeline.h"
#include "runtime/stream/frame_source.h"

namespace sphstream::test {
namespace {

using runtime::FrameResult;
using runtime::FrameSource;

std::unique_ptr<FrameSource> snapshot_source(const formats::ParticleBatch& batch) {
  return keyed_snapshot(batch, false);  // the column mode reads no density
}

// The frame with a GPU node cache of `cache` bytes (resident), or without one.
FrameResult draw(FrameSource& source, const runtime::Camera& cam, const runtime::RenderSettings& s,
                 bool resident, std::uint64_t cache = kResidentCache) {
  return draw_frame(source, cam, s, resident ? cache : 0);
}

// The resident frame against the host-prepared one: the same particles in view, the image to
// MatchesTheHostPreparedFrame's bounds (3e-6 rel. L2, 1e-5 of the peak; see there).
void expect_as_on_the_host(const FrameResult& gpu, const FrameResult& host) {
  EXPECT_EQ(gpu.particles_in_view, host.particles_in_view);
  const ImageDiff d = compare(gpu.render.image, host.render.image);
  EXPECT_LT(d.rel_l2, 3e-6);
  EXPECT_LT(d.max_rel_peak, 1e-5);
}

// Resident against host-prepared, the same frame. They differ in
// - the order of each pixel's float sums: a bucket's splats come in the order their work groups
//   arrive (Column.PartsAddUpToTheWholeFrame bounds reordering by 1e-6 rel. L2);
// - where a footprint's box ends (float against double), where the kernel is 0;
// - LOD on, a footprint whose radius lies within float rounding of a level's threshold going to
//   the other level, which changes it by that level's interpolation error (<= 3e-4 of its own
//   norm, ColumnLodError): one in 10⁴ particles flipping would add ~3e-6.
// Measured 1.3e-7-3.0e-7 rel. L2 and 4e-7-1e-6 of the peak in these four views (at 10⁵
// particles and 256², 6e-6): bounds 3e-6 and 1e-5. The depth range is the same fit in float
// (~1e-7 relative).
TEST(ResidentColumn, MatchesTheHostPreparedFrame) {
  const auto source = snapshot_source(plummer(20000));
  struct View {
    glm::dvec3 eye, look_at;
    double lod;
  };
  for (const View& v :
       {View{{0, 0, 8}, {0, 0, 0}, 0.0}, View{{0, 0, 8}, {0, 0, 0}, 16.0},
        View{{0.8, 0.3, 2.5}, {1.5, 0, 0}, 3.0}, View{{0, 0, 1.0}, {0, 0, 0}, 6.0}}) {
    SCOPED_TRACE(::testing::Message() << "eye z " << v.eye.z << ", LOD " << v.lod);
    const runtime::Camera cam = make_camera(128, 96, v.eye, v.look_at, 50.0);
    const FrameResult host = draw(*source, cam, column_settings(v.lod), false);
    const FrameResult gpu = draw(*source, cam, column_settings(v.lod), true);
    ASSERT_TRUE(gpu.render.depth.has_value());
    EXPECT_FALSE(host.render.depth.has_value());
    expect_as_on_the_host(gpu, host);
    EXPECT_NEAR(gpu.depth.z_near, host.depth.z_near, 1e-6 * host.depth.z_far);
    EXPECT_NEAR(gpu.depth.z_far, host.depth.z_far, 1e-6 * host.depth.z_far);
    EXPECT_EQ(gpu.render.stats.extra["splat_levels"], host.render.stats.extra["splat_levels"]);
    EXPECT_EQ(gpu.render.stats.extra["splats_clipped"], host.render.stats.extra["splats_clipped"]);
    const double pairs = double(host.render.stats.particle_pixel_pairs);
    EXPECT_NEAR(double(gpu.render.stats.particle_pixel_pairs), pairs, 1e-4 * pairs);
    const double estimate = host.render.stats.extra["lod_error_estimate"];
    EXPECT_NEAR(gpu.render.stats.extra["lod_error_estimate"].get<double>(), estimate,
                0.01 * estimate + 1e-12);
  }
}

// LOD off against the exact double-precision reference: Column.ExactSplattingMatchesReference's
// bounds, the same per-pixel float evaluation.
TEST(ResidentColumn, ExactFrameMatchesTheReference) {
  const auto source = snapshot_source(plummer(20000));
  const runtime::Camera cam = make_camera(128, 96);
  const FrameResult gpu = draw(*source, cam, column_settings(0.0), true);
  auto f = prepare(plummer(20000), cam, column_settings(0.0));
  const auto ref = runtime::ReferenceRenderer().render(f->frame());
  const ImageDiff d = compare(gpu.render.image, ref.image);
  EXPECT_LT(d.rel_l2, 1e-5);
  EXPECT_LT(d.max_rel_peak, 1e-4);
}

// The user's near and far planes clip as on the host: the partial integrals of
// Column.NearAndFarPlanesClipSupports, the same frame.
TEST(ResidentColumn, NearAndFarPlanesClipAsOnTheHost) {
  const auto source = snapshot_source(plummer(20000));
  runtime::Camera cam = make_camera(96, 96, {0, 0, 2.0}, {0, 0, 0}, 60.0);
  cam.z_near = 1.5;
  cam.z_far = 3.0;
  const FrameResult host = draw(*source, cam, column_settings(0.0), false);
  const FrameResult gpu = draw(*source, cam, column_settings(0.0), true);
  EXPECT_EQ(gpu.depth.z_near, 1.5);
  EXPECT_EQ(gpu.depth.z_far, 3.0);
  EXPECT_GT(gpu.render.stats.extra["splats_clipped"].get<std::size_t>(), 0u);
  const ImageDiff d = compare(gpu.render.image, host.render.image);
  EXPECT_LT(d.rel_l2, 3e-6);  // measured 3.2e-7: MatchesTheHostPreparedFrame's bound
  // A near plane behind the far one is refused, as by the host's pipeline.
  cam.z_near = 3.0;
  cam.z_far = 1.5;
  EXPECT_THROW(draw(*source, cam, column_settings(0.0), true), std::invalid_argument);
}

// Positions 10⁹ from the origin, the camera with them: each part's origin is transformed in
// double, the positions relative to it in float, so the image is the one at the origin up to
// float rounding. (Positions made float as they are would be 64 units apart at 10⁹, 16 times
// the whole sphere.)
TEST(ResidentColumn, PrecisionHoldsAtOffsetsOf1e9) {
  FrameResult at_origin, far_away;
  draw_at_origin_and_far_away(128, 96, false, column_settings(16.0), at_origin, far_away);
  // The particles' positions themselves round to 1e9·2^-53 ≈ 1e-7 in double, 3e-8 of a
  // smoothing length in the sphere's core. Measured 2.6e-7 rel. L2: the bounds of
  // MatchesTheHostPreparedFrame.
  const ImageDiff d = compare(far_away.render.image, at_origin.render.image);
  EXPECT_LT(d.rel_l2, 3e-6);
  EXPECT_LT(d.max_rel_peak, 1e-5);
}

// A part larger than an arena block (a 1 MiB cache has blocks of 2^16 particles) is drawn from
// its extents in two blocks, two dispatches a pass: the image of the host-prepared frame.
TEST(ResidentColumn, APartLargerThanABlockIsDrawnWhole) {
  const auto source = snapshot_source(plummer(70000));
  const runtime::Camera cam = make_camera(128, 96, {0.3, 0.2, 6.0}, {0, 0, 0}, 45.0);
  const FrameResult host = draw(*source, cam, column_settings(16.0), false);
  const FrameResult gpu = draw(*source, cam, column_settings(16.0), true, std::uint64_t(1) << 20);
  EXPECT_EQ(gpu.render.stats.extra["dispatches"], 3 * 2);
  expect_as_on_the_host(gpu, host);
}

// A frame of several parts (the periodic box's images are a part of their own) and frames split
// into splatting parts: the real cosmological box, drawn resident and on the host.
TEST(ResidentColumn, PeriodicBoxAndSplattingPartsAsOnTheHost) {
  FrameSource box = cosmological_box(false);
  ASSERT_TRUE(box.periodic_box().enabled());
  const runtime::Camera cam = box_camera(box, 128);
  const FrameResult host = draw(box, cam, column_settings(16.0), false);
  for (const std::size_t part : {runtime::kColumnPart, std::size_t(997)}) {
    gl_renderer().set_column_part(part);
    const FrameResult gpu = draw(box, cam, column_settings(16.0), true);
    gl_renderer().set_column_part(runtime::kColumnPart);
    SCOPED_TRACE(::testing::Message() << "parts of " << part);
    EXPECT_EQ(cache_of(gpu)["uploaded_nodes"], 2);  // the snapshot and its images
    if (part < runtime::kColumnPart) {
      EXPECT_GT(gpu.render.stats.extra["prepare_parts"].get<int>(), 30);
    }
    expect_as_on_the_host(gpu, host);  // measured 6.3e-7 rel. L2, 1.5e-6 of the peak
  }
}

// The box's periodic continuation (--periodic tile): every copy in view is the same resident
// part under its own shift, uploaded once.
TEST(ResidentColumn, TiledCopiesShareTheirPart) {
  runtime::SourceOptions o;
  o.density = false;
  o.tile = true;
  FrameSource box({std::string(SPHSTREAM_SHARED_DATA) + "/gadget2-lcdm-gas-z0.hdf5"}, o);
  const double side = box.periodic_box().size;
  const glm::dvec3 centre = box.periodic_box().lo + glm::dvec3(0.5 * side);
  const runtime::Camera cam = make_camera(96, 96, centre + glm::dvec3(0.1, 0.2, 0.3) * side,
                                          centre + glm::dvec3(3 * side, 0, 0), 60.0);
  const FrameResult host = draw(box, cam, column_settings(16.0), false);
  const FrameResult gpu = draw(box, cam, column_settings(16.0), true);
  ASSERT_GT(box.acquire(runtime::ViewTransform(cam), runtime::Fidelity::Exact).box_copies, 3u);
  EXPECT_EQ(cache_of(gpu)["uploaded_nodes"], 1);
  expect_as_on_the_host(gpu, host);
}

// Nothing in view: a blank image, no particle in view, the depth range empty.
TEST(ResidentColumn, EmptyFrustumGivesABlankImage) {
  const auto source = snapshot_source(plummer(20000));
  const FrameResult gpu =
      draw(*source, make_camera(64, 64, {0, 0, 8}, {0, 0, 20}), column_settings(16.0), true);
  EXPECT_EQ(gpu.particles_in_view, 0u);
  EXPECT_TRUE(gpu.depth.empty);
  for (const float v : gpu.render.image.pixels) ASSERT_EQ(v, 0.0f);
}

using ResidentStore = ResidentStoreTest;

// A fly-through's frames: the first uploads its cut, the same view again uploads nothing and
// finds every node resident, a view turned a little uploads only the nodes new to it; each frame
// is the host-prepared one's.
TEST_F(ResidentStore, AFrameUploadsOnlyTheNodesNewToIt) {
  const auto src = source(false);
  const auto s = column_settings(16.0);
  gl_renderer().set_gpu_cache(kResidentCache);
  const FrameResult first = frame(*src, 0.0, 128, s);
  const std::uint64_t nodes = first.render.stats.extra["gpu_cache"]["uploaded_nodes"];
  ASSERT_GT(nodes, 20u);
  EXPECT_EQ(cache_of(first)["hits"], 0);
  const FrameResult again = frame(*src, 0.0, 128, s);
  EXPECT_EQ(cache_of(again)["uploaded_bytes"], 0);
  EXPECT_EQ(cache_of(again)["hits"], nodes);
  EXPECT_LT(compare(again.render.image, first.render.image).rel_l2, 1e-6);  // sums reordered
  const FrameResult turned = frame(*src, 0.3, 128, s);
  const std::uint64_t cut_bytes =
      runtime::gl::gpu_node_bytes(turned.render.stats.particles_in_view);
  EXPECT_GT(cache_of(turned)["hits"].get<std::uint64_t>(), 0u);
  EXPECT_LT(cache_of(turned)["uploaded_bytes"].get<std::uint64_t>(), cut_bytes);
  gl_renderer().set_gpu_cache(0);
  const FrameResult host = frame(*src, 0.3, 128, s);
  const ImageDiff d = compare(turned.render.image, host.render.image);
  EXPECT_LT(d.rel_l2, 3e-6);  // measured 2.1e-7
}

// The cache itself: parts of the frame being drawn stay, the least recently used go first, a
// key that names another number of particles is uploaded anew, and end_frame() cuts the cache
// back to its capacity.
TEST(GpuNodeCache, LeastRecentlyUsedOutFirst) {
  gl_renderer();  // a current context
  formats::ParticleBatch a = plummer(100), b = plummer(100, 8), c = plummer(100, 9);
  const auto ca = formats::columns_of(a), cb = formats::columns_of(b), cc = formats::columns_of(c);
  runtime::gl::GpuMemoryTally tally;
  runtime::gl::GpuNodeCache cache(2 * runtime::gl::gpu_node_bytes(100), &tally);
  cache.begin_frame();
  cache.acquire(1, ca);
  cache.acquire(2, cb);
  cache.end_frame();
  EXPECT_EQ(cache.stats().uploaded_nodes, 2u);
  EXPECT_EQ(cache.stats().resident_nodes, 2u);
  cache.begin_frame();
  cache.acquire(2, cb);  // 2 is now the more recent
  cache.acquire(3, cc);  // evicts 1
  cache.end_frame();
  EXPECT_EQ(cache.stats().hits, 1u);
  EXPECT_EQ(cache.stats().evicted_nodes, 1u);
  cache.begin_frame();
  cache.acquire(2, cb);
  cache.acquire(3, cc);
  EXPECT_EQ(cache.stats().hits, 2u);
  const runtime::gl::GpuNode& one = cache.acquire(1, ca);  // back: evicts neither 2 nor 3 now
  EXPECT_EQ(one.count, 100u);
  EXPECT_EQ(cache.stats().uploaded_nodes, 1u);
  EXPECT_EQ(cache.stats().evicted_nodes, 0u);  // over capacity within the frame
  cache.end_frame();
  EXPECT_EQ(cache.stats().resident_nodes, 2u);  // 1, the frame's most recent, out
  EXPECT_EQ(cache.stats().evicted_nodes, 1u);
  EXPECT_EQ(cache.stats().resident_bytes, 2 * runtime::gl::gpu_node_bytes(100));
  cache.begin_frame();
  cache.acquire(2, cb);
  cache.acquire(3, cc);
  EXPECT_EQ(cache.stats().hits, 2u);      // what the last frame acquired first stayed
  EXPECT_EQ(cache.arena().blocks(), 1u);  // the parts share one block
  formats::ParticleBatch fewer = plummer(100, 10);
  fewer.resize(50);
  EXPECT_EQ(cache.acquire(3, formats::columns_of(fewer)).count, 50u);
  EXPECT_EQ(cache.stats().uploaded_nodes, 1u);
  cache.end_frame();
}

// A cut larger than the cache, frame after frame: the first frame uploads it all, each later
// one only what exceeds the capacity (plain LRU would miss every part: the next frame asks
// first for the parts it evicted first).
TEST(GpuNodeCache, ACutLargerThanTheCacheUploadsOnlyItsExcess) {
  gl_renderer();  // a current context
  std::vector<formats::ParticleBatch> parts;
  for (std::uint64_t k = 0; k < 5; ++k) parts.push_back(plummer(100, 20 + k));
  runtime::gl::GpuMemoryTally tally;
  runtime::gl::GpuNodeCache cache(3 * runtime::gl::gpu_node_bytes(100), &tally);
  for (int frame = 0; frame < 3; ++frame) {
    cache.begin_frame();
    for (std::uint64_t k = 0; k < parts.size(); ++k)
      cache.acquire(k, formats::columns_of(parts[k]));
    EXPECT_EQ(cache.stats().uploaded_nodes, frame == 0 ? 5u : 2u) << frame;
    EXPECT_EQ(cache.stats().hits, frame == 0 ? 0u : 3u) << frame;
    cache.end_frame();
    EXPECT_EQ(cache.stats().resident_nodes, 3u) << frame;
  }
}

TEST(GpuArena, FirstFitCoalescesAndReleasesBlocks) {
  gl_renderer();  // a current context
  runtime::gl::GpuMemoryTally tally;
  runtime::gl::GpuArena arena(1000, &tally);
  const auto a = arena.allocate(400), b = arena.allocate(400), c = arena.allocate(400);
  EXPECT_EQ(a.block, 0u);
  EXPECT_EQ(b.first, 400u);
  EXPECT_EQ(c.block, 1u);  // 200 left in block 0: too few
  EXPECT_EQ(tally.current, 2 * runtime::gl::gpu_node_bytes(1000));
  arena.free(a);
  const auto d = arena.allocate(150);  // first fit: where a was
  EXPECT_EQ(d.block, 0u);
  EXPECT_EQ(d.first, 0u);
  arena.free(b);  // [150, 1000) free again, one run
  const auto e = arena.allocate(850);
  EXPECT_EQ(e.block, 0u);
  EXPECT_EQ(e.first, 150u);
  arena.free(d);
  arena.free(e);  // block 0 wholly free: released
  EXPECT_EQ(arena.blocks(), 1u);
  EXPECT_EQ(tally.current, runtime::gl::gpu_node_bytes(1000));
  const auto f = arena.allocate(1000);  // block 0's slot again
  EXPECT_EQ(f.block, 0u);
  EXPECT_THROW(arena.allocate(1001), std::logic_error);

  runtime::gl::GpuNodeCache cache(std::uint64_t(1) << 20, &tally);  // blocks of 2^16
  const formats::ParticleBatch big = plummer(70000);
  cache.begin_frame();
  const runtime::gl::GpuNode& node = cache.acquire(1, formats::columns_of(big));
  ASSERT_EQ(node.extents.size(), 2u);
  EXPECT_EQ(node.extents[0].n, 65536u);
  EXPECT_EQ(node.extents[1].part_first, 65536u);
  EXPECT_EQ(node.extents[1].n, 70000u - 65536u);
  cache.end_frame();
}

}  // namespace
}  // namespace sphstream::test
