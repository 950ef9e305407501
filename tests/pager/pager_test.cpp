// The pager (runtime/pager): exact frames are the LOD cut node for node, the node cache carries
// nodes between frames within its capacity, prefetched nodes are not read again, and a frame
// served from resident nodes only covers every cut node exactly once (by itself or by one
// stand-in ancestor), conserving the mass, until the loads land and the cut itself is served.
#include <gtest/gtest.h>

#include <numeric>
#include <unordered_set>

#include <oneapi/tbb/global_control.h>

#include "preprocess/particles_fixture.h"
#include "preprocess/store_build_fixture.h"
#include "runtime/core/lod_cut.h"
#include "runtime/pager/node_cache.h"
#include "runtime/pager/pager.h"

namespace sphstream::runtime {
namespace {

double mass_of(const formats::ParticleBatch& b) {
  return std::accumulate(b.mass.begin(), b.mass.end(), 0.0);
}

class PagerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::ScratchDir;
    preprocess::PreprocessConfig cfg;
    cfg.tree.leaf_capacity = 256;
    test::build_from_batch(test::make_particles({.n = 30000, .seed = 5}), dir_->file("s.store"),
                           cfg);
  }
  static void TearDownTestSuite() { delete dir_; }
  void SetUp() override { store_ = std::make_unique<formats::StoreReader>(dir_->file("s.store")); }

  // A camera 2.5 box sizes from the data centre, looking at it from a corner direction.
  ViewTransform view() const {
    const auto& h = store_->header();
    glm::dvec3 lo(h.data_lo[0], h.data_lo[1], h.data_lo[2]);
    glm::dvec3 hi(h.data_hi[0], h.data_hi[1], h.data_hi[2]);
    Camera cam;
    cam.look_at = 0.5 * (lo + hi);
    cam.eye = cam.look_at + glm::length(hi - lo) * glm::dvec3(0.6, 0.5, 1.2);
    cam.fov_y_deg = 30;  // sees part of the data: some nodes are culled
    cam.width = cam.height = 256;
    return ViewTransform(cam);
  }
  std::vector<std::uint32_t> cut(double lambda) const {
    return lod_cut(store_->nodes(), view(), lambda);
  }

  static test::ScratchDir* dir_;
  std::unique_ptr<formats::StoreReader> store_;
};
test::ScratchDir* PagerTest::dir_ = nullptr;

TEST_F(PagerTest, ExactFrameIsTheCutNodeForNode) {
  const std::vector<std::uint32_t> c = cut(1.0);
  ASSERT_GT(c.size(), 10u);
  Pager pager(*store_, {});
  const FrameNodes f = pager.acquire(c);
  ASSERT_EQ(f.nodes, c);
  ASSERT_EQ(f.batches.size(), c.size());
  EXPECT_EQ(f.hits + f.loaded, c.size());
  for (std::size_t k = 0; k < c.size(); ++k) {
    const formats::ParticleBatch want = store_->read_node(c[k]);
    ASSERT_EQ(f.batches[k]->size(), want.size());
    EXPECT_EQ(f.batches[k]->x, want.x);
    EXPECT_EQ(f.batches[k]->mass, want.mass);
  }
}

TEST_F(PagerTest, CacheCarriesNodesBetweenFramesWithinItsCapacity) {
  const std::vector<std::uint32_t> c = cut(0.5);
  {
    Pager pager(*store_, {});
    pager.acquire(c);
    const std::uint64_t read = pager.stats().nodes_read;
    const FrameNodes again = pager.acquire(c);
    EXPECT_EQ(again.loaded, 0u);
    EXPECT_EQ(again.hits, c.size());
    EXPECT_EQ(pager.stats().nodes_read, read);
  }
  {
    PagerOptions none;
    none.cache_bytes = 0;
    none.resident_bytes = 0;  // the root only
    Pager pager(*store_, none);
    const FrameNodes first = pager.acquire(c);
    const FrameNodes again = pager.acquire(c);
    EXPECT_EQ(again.loaded, first.loaded);  // nothing kept: every node read again
    EXPECT_EQ(pager.stats().cache_bytes, 0u);
  }
  {
    // Room for about a third of the frame: the cache never holds more than its capacity.
    std::uint64_t frame_bytes = 0;
    for (std::uint32_t n : c) frame_bytes += batch_bytes(store_->read_node(n));
    PagerOptions third;
    third.cache_bytes = frame_bytes / 3;
    third.resident_bytes = 0;
    Pager pager(*store_, third);
    pager.acquire(c);
    EXPECT_LE(pager.stats().cache_bytes, third.cache_bytes);
    EXPECT_GT(pager.stats().evictions, 0u);
  }
}

TEST_F(PagerTest, PrefetchedNodesAreNotReadAgain) {
  const std::vector<std::uint32_t> c = cut(0.5);
  Pager pager(*store_, {});
  pager.request(c);
  pager.wait_idle();
  const std::uint64_t read = pager.stats().nodes_read;
  const FrameNodes f = pager.acquire(c);
  EXPECT_EQ(f.loaded, 0u);
  EXPECT_EQ(pager.stats().nodes_read, read);
}

TEST_F(PagerTest, StandInsCoverTheCutOnceAndGiveWayToIt) {
  const std::vector<std::uint32_t> c = cut(0.5);
  PagerOptions o;
  o.resident_bytes = 0;  // the root only
  Pager pager(*store_, o);
  const auto& nodes = store_->nodes();
  const FrameNodes cold = pager.acquire_resident(c);
  EXPECT_EQ(cold.missing + cold.hits, c.size());
  EXPECT_GE(cold.stand_ins, 1u);
  // Every cut node is covered by exactly one served node: itself or one ancestor.
  const std::unordered_set<std::uint32_t> served(cold.nodes.begin(), cold.nodes.end());
  for (std::uint32_t n : c) {
    int cover = 0;
    for (std::uint32_t a = n; a != formats::kNoNode; a = nodes[a].parent) cover += served.count(a);
    EXPECT_EQ(cover, 1) << "cut node " << n;
  }
  // Stand-ins carry their subtree's mass (the store's conservation law), so the frame's mass is
  // the served nodes' subtree masses.
  double mass = 0.0, want = 0.0;
  for (std::size_t k = 0; k < cold.nodes.size(); ++k) {
    mass += mass_of(*cold.batches[k]);
    want += nodes[cold.nodes[k]].mass;
  }
  EXPECT_NEAR(mass, want, 1e-6 * want);

  pager.wait_idle();  // the loads acquire_resident started
  const FrameNodes warm = pager.acquire_resident(c);
  EXPECT_EQ(warm.stand_ins, 0u);
  EXPECT_EQ(warm.missing, 0u);
  EXPECT_EQ(warm.nodes, c);
}

// One thread in all (a 1-CPU container, or `--threads 1`): TBB has no worker to run prefetches,
// so acquire() must complete them itself rather than wait for a worker that never comes.
TEST_F(PagerTest, ExactFramesCompleteWithoutWorkerThreads) {
  const tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
  const std::vector<std::uint32_t> c = cut(0.5);
  Pager pager(*store_, {});
  pager.request(c);
  const FrameNodes f = pager.acquire(c);
  ASSERT_EQ(f.nodes, c);
  EXPECT_EQ(f.hits + f.loaded, c.size());
  for (const auto& b : f.batches) EXPECT_GT(b->size(), 0u);
}

TEST(NodeCache, EvictsLeastRecentlyUsedFirst) {
  auto batch = [](std::size_t n) {
    formats::ParticleBatch b;
    b.x.assign(n, 0.0);
    return std::make_shared<const formats::ParticleBatch>(std::move(b));
  };
  NodeCache cache(3 * 100 * sizeof(double));
  cache.insert(1, batch(100));
  cache.insert(2, batch(100));
  cache.insert(3, batch(100));
  ASSERT_TRUE(cache.find(1));  // 1 is now the most recent: 2 goes first
  EXPECT_EQ(cache.insert(4, batch(100)), 1u);
  EXPECT_FALSE(cache.contains(2));
  EXPECT_TRUE(cache.contains(1) && cache.contains(3) && cache.contains(4));
  EXPECT_EQ(cache.bytes(), 3 * 100 * sizeof(double));
  EXPECT_EQ(cache.insert(5, batch(1000)), 0u);  // larger than the capacity: not kept
  EXPECT_FALSE(cache.contains(5));
}

}  // namespace
}  // namespace sphstream::runtime
