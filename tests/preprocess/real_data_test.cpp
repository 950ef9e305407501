// A store built from a real GADGET-2 snapshot (tests/data) holds every input particle with
// every attribute within the format's stated bounds, and passes verify.
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "formats/snapshot_reader.h"
#include "formats/store_reader.h"
#include "particles_fixture.h"
#include "preprocess/builder.h"

namespace sphstream {
namespace {

TEST(RealData, GadgetSnapshotRoundTripsThroughTheStore) {
  const std::string input = std::string(SPHSTREAM_SHARED_DATA) + "/gadget2-lcdm-gas-z0.hdf5";
  formats::ReadOptions opts;
  opts.fields = {"*"};
  const formats::ParticleBatch in = formats::read_snapshot({input}, opts);
  ASSERT_TRUE(in.fields.count("ParticleIDs"));

  test::ScratchDir dir;
  auto reader = formats::open_snapshot({input}, opts);
  preprocess::PreprocessConfig cfg;
  cfg.tree.leaf_capacity = 1024;
  cfg.force_chunked = true;  // the out-of-core path on real data
  cfg.max_chunk_particles = 4096;
  const auto stats = preprocess::build_store(*reader, dir.file("z0.store"), cfg);
  EXPECT_GT(stats.chunks, 1u);
  const formats::VerifyReport v = formats::verify_store(dir.file("z0.store"));
  ASSERT_TRUE(v.ok) << v.message;

  formats::StoreReader store(dir.file("z0.store"));
  EXPECT_EQ(store.header().particle_count, in.size());
  EXPECT_EQ(store.header().provenance.input_format, "gadget-hdf5");
  std::map<std::uint64_t, std::size_t> by_id;
  const auto& ids = in.fields.at("ParticleIDs");
  for (std::size_t i = 0; i < in.size(); ++i) by_id[std::uint64_t(ids[i])] = i;
  ASSERT_EQ(by_id.size(), in.size());

  std::size_t seen = 0;
  for (std::uint32_t n = 0; n < store.nodes().size(); ++n) {
    if (!store.nodes()[n].leaf()) continue;
    const formats::ParticleBatch out = store.read_node(n);
    for (std::size_t k = 0; k < out.size(); ++k, ++seen) {
      const auto it = by_id.find(std::uint64_t(out.fields.at("ParticleIDs")[k]));
      ASSERT_NE(it, by_id.end());
      const std::size_t i = it->second;
      // Positions within 1e-3 h (+ 2 ulp of the coordinate, ~1e-11 here); scalars within
      // 2^-24 relative (float32 frames; the file's float32 columns come back exactly).
      const double ulp2 = 2 * 50000 * 2.3e-16;
      EXPECT_LE(std::fabs(out.x[k] - in.x[i]), 1e-3 * in.h[i] + ulp2);
      EXPECT_LE(std::fabs(out.y[k] - in.y[i]), 1e-3 * in.h[i] + ulp2);
      EXPECT_LE(std::fabs(out.z[k] - in.z[i]), 1e-3 * in.h[i] + ulp2);
      auto near = [](double a, double b) {
        return std::fabs(a - b) <= std::ldexp(std::fabs(b), -24);
      };
      EXPECT_TRUE(near(out.h[k], in.h[i]));
      EXPECT_TRUE(near(out.mass[k], in.mass[i]));
      EXPECT_TRUE(near(out.density[k], in.density[i]));
      for (const auto& [name, col] : in.fields)
        EXPECT_TRUE(near(out.fields.at(name)[k], col[i])) << name;
      EXPECT_EQ(out.density[k], in.density[i]);  // a float32 column of the file: exact
    }
  }
  EXPECT_EQ(seen, in.size());
}

}  // namespace
}  // namespace sphstream
