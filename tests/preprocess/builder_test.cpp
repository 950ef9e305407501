// The out-of-core builder: a store built through many chunk files under a small budget equals
// the one built in memory; verify catches a flipped byte in any payload frame and names the node;
// temporaries are removed on success, on failure and by the next run; peak RSS stays within
// the budget + 10 % on an input several times larger than the budget.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "formats/input_error.h"
#include "formats/store_reader.h"
#include "particles_fixture.h"
#include "preprocess/batch_source.h"
#include "preprocess/builder.h"
#include "preprocess/memory_budget.h"
#include "store_build_fixture.h"

namespace sphstream {
namespace {

namespace fs = std::filesystem;

TEST(Builder, ChunkedBuildEqualsInMemoryBuild) {
  test::ScratchDir dir;
  const formats::ParticleBatch p = test::make_particles({.n = 60000, .seed = 21});
  preprocess::PreprocessConfig cfg;
  cfg.tree.leaf_capacity = 512;
  const auto mem = test::build_from_batch(p, dir.file("mem.store"), cfg);
  EXPECT_EQ(mem.chunks, 0u);
  cfg.force_chunked = true;
  cfg.max_chunk_particles = 4000;
  const auto chunked = test::build_from_batch(p, dir.file("chunk.store"), cfg);
  EXPECT_GT(chunked.chunks, 10u);
  EXPECT_EQ(chunked.split_again, 0u);

  // A 4³ counting grid: its cells hold far more than a chunk may, so they are split again
  // through a second round of passes over their chunk files.
  cfg.grid_level = 2;
  const auto nested = test::build_from_batch(p, dir.file("nested.store"), cfg);
  EXPECT_GT(nested.split_again, 0u);

  formats::StoreReader a(dir.file("mem.store"));
  for (const char* other : {"chunk.store", "nested.store"}) {
    formats::StoreReader b(dir.file(other));
    EXPECT_EQ(formats::header_to_json(a.header()), formats::header_to_json(b.header()));
    ASSERT_EQ(a.nodes().size(), b.nodes().size());
    for (std::size_t i = 0; i < a.nodes().size(); ++i) {
      formats::NodeRecord ra = a.nodes()[i], rb = b.nodes()[i];
      // Payload order differs (chunks finish in any order); everything else is identical,
      // including each frame's size and checksum, i.e. the compressed bytes.
      for (auto& c : ra.columns) c.offset = 0;
      for (auto& c : rb.columns) c.offset = 0;
      ASSERT_EQ(ra, rb) << other << " node " << i;
    }
    EXPECT_TRUE(formats::verify_store(dir.file(other)).ok);
  }
  EXPECT_EQ(a.header().particle_count, p.size());
}

TEST(Builder, VerifyNamesTheNodeOfAFlippedPayloadByte) {
  test::ScratchDir dir;
  const std::string path = dir.file("s.store");
  preprocess::PreprocessConfig cfg;
  cfg.tree.leaf_capacity = 300;
  test::build_from_batch(test::make_particles({.n = 8000, .seed = 4}), path, cfg);
  const formats::VerifyReport good = formats::verify_store(path);
  ASSERT_TRUE(good.ok) << good.message;
  std::vector<char> bytes;
  {
    std::ifstream in(path, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  formats::StoreReader store(path);
  const std::size_t nodes = store.nodes().size(), cols = store.header().columns.size();
  ASSERT_GT(nodes, 8u);
  // Every column of the first, a middle and the last node; one byte inside the frame each.
  for (std::uint32_t node :
       {std::uint32_t(0), std::uint32_t(nodes / 2), std::uint32_t(nodes - 1)}) {
    for (std::size_t c = 0; c < cols; ++c) {
      const formats::ColumnRef& ref = store.nodes()[node].columns[c];
      std::vector<char> bad = bytes;
      bad[ref.offset + ref.size / 2] ^= 0x01;
      const std::string damaged = dir.file("bad.store");
      std::ofstream(damaged, std::ios::binary | std::ios::trunc).write(bad.data(), bad.size());
      const formats::VerifyReport r = formats::verify_store(damaged);
      EXPECT_FALSE(r.ok);
      EXPECT_EQ(r.message.rfind("node " + std::to_string(node) + " ", 0), 0u) << r.message;
      EXPECT_NE(r.message.find(store.header().columns[c].name), std::string::npos) << r.message;
      formats::StoreReader opened(damaged);  // the table is intact: it opens...
      EXPECT_THROW(opened.read_node(node), formats::InputError);  // ...but the node is refused
    }
  }
}

// A source whose read() fails half-way, like a corrupt input file.
class FailingSource : public preprocess::BatchSource {
 public:
  using BatchSource::BatchSource;
  formats::ParticleBatch read(std::uint64_t first, std::uint64_t n) override {
    // Reads 1-3 are the probe, the scan and the counting pass: fail in the distribution.
    if (++reads_ > 3) throw formats::InputError("input.hdf5", "PartType0/Masses", 1234, "m <= 0");
    return BatchSource::read(first, n);
  }

 private:
  int reads_ = 0;
};

TEST(Builder, TemporariesRemovedOnSuccessFailureAndNextRun) {
  test::ScratchDir dir;
  const std::string path = dir.file("s.store");
  preprocess::PreprocessConfig cfg;
  cfg.force_chunked = true;
  cfg.max_chunk_particles = 2000;
  cfg.tree.leaf_capacity = 500;
  const formats::ParticleBatch p = test::make_particles({.n = 10000});
  test::build_from_batch(p, path, cfg);
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator{}), 1);

  // Failure during distribution: nothing new at all is left behind, the old store untouched.
  const auto before = fs::file_size(path);
  FailingSource failing(p);
  preprocess::PreprocessConfig small = cfg;
  small.memory = preprocess::current_rss_bytes() + (40u << 20);  // batches of ~1e4 particles
  EXPECT_THROW(preprocess::build_store(failing, path, small), formats::InputError);
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator{}), 1);
  EXPECT_EQ(fs::file_size(path), before);

  // A killed run's leftovers (process 999999999 cannot exist: above pid_max) go on the next run.
  fs::create_directories(path + ".chunks-999999999");
  std::ofstream(path + ".chunks-999999999/chunk-0.f64") << "x";
  std::ofstream(path + ".tmp-999999999") << "partial";
  EXPECT_THROW(formats::StoreReader(path + ".tmp-999999999"), formats::InputError);
  test::build_from_batch(p, path, cfg);
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator{}), 1);
}

TEST(Builder, ParsesSizes) {
  EXPECT_EQ(preprocess::parse_size("512M"), 512ull << 20);
  EXPECT_EQ(preprocess::parse_size("2G"), 2ull << 30);
  EXPECT_EQ(preprocess::parse_size("64k"), 64ull << 10);
  EXPECT_EQ(preprocess::parse_size("1.5G"), 3ull << 29);
  EXPECT_EQ(preprocess::parse_size("1000"), 1000ull);
  EXPECT_THROW(preprocess::parse_size("2X"), std::invalid_argument);
  EXPECT_THROW(preprocess::parse_size("-1G"), std::invalid_argument);
}

// Runs in a fresh process (this executable re-run with a filter), so that VmHWM measures the
// build alone. Input: 1.5e6 generated particles x 9 float64 columns = 108 MB of particle data,
// never held whole; budget 40 MiB.
// Under ASan (the sanitizer suite) the process itself is bigger: its runtime and shadow memory
// put ~21 MiB in RSS before the build starts, redzones and shadow add to every allocation, and
// freed memory is held in quarantine (which the child turns off: 504 MiB with it, 64.5 without,
// for the 40 MiB budget; 80.6 for 64). So the budget is one such a binary meets, 96 MiB, and the
// input grows with it to stay over twice the budget; the assertion is the same.
#ifdef SPHSTREAM_SANITIZED
constexpr std::uint64_t kBudgetMiB = 96, kParticles = 3600000;
constexpr const char* kChildOptions = "ASAN_OPTIONS=${ASAN_OPTIONS}:quarantine_size_mb=0 ";
#else
constexpr std::uint64_t kBudgetMiB = 40, kParticles = 1500000;
constexpr const char* kChildOptions = "";
#endif
constexpr const char* kRssChildEnv = "SPHSTREAM_PREPROCESS_RSS_CHILD";

TEST(BuilderMemory, PeakRssWithinBudgetOnInputLargerThanIt) {
  const std::uint64_t budget = kBudgetMiB << 20;
  if (std::getenv(kRssChildEnv) == nullptr) {
    const std::string cmd = std::string(kChildOptions) + kRssChildEnv + "=1 /proc/" +
                            std::to_string(::getpid()) +
                            "/exe --gtest_filter=BuilderMemory.* > /dev/null 2>&1";
    const int status = std::system(cmd.c_str());
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 0) << "the child build exceeded its budget; run " << cmd;
    return;
  }
  test::ScratchDir dir;
  test::GeneratedSource source({.n = kParticles, .seed = 9});
  preprocess::PreprocessConfig cfg;
  cfg.memory = budget;
  const auto stats = preprocess::build_store(source, dir.file("big.store"), cfg);
  EXPECT_GT(stats.chunks, 4u);
  EXPECT_GT(stats.input_particle_bytes, 2 * budget);
  const std::uint64_t peak = preprocess::peak_rss_bytes();
  std::printf(
      "peak RSS %.1f MiB for budget %.1f MiB (granted at most %.1f of %.1f MiB, %llu chunks, %llu "
      "overcommitted)\n",
      peak / 1048576.0, budget / 1048576.0, stats.budget_peak / 1048576.0,
      stats.budget_bytes / 1048576.0, (unsigned long long)stats.chunks,
      (unsigned long long)stats.overcommitted);
  EXPECT_LE(peak, budget + budget / 10);
  EXPECT_TRUE(formats::verify_store(dir.file("big.store")).ok);
}

}  // namespace
}  // namespace sphstream
