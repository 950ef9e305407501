// Generated snapshots read back through the project's own readers (formats/snapshot_reader.h):
// the writers and readers agree on layout, the smoothing-length convention (h = H/2) and
// precision, for GADGET HDF5 (single and multi-file) and GADGET-1 (float32 and float64).
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include "formats/snapshot_reader.h"
#include "formats/snapshot_writer.h"
#include "generate/stiff_scene.h"

namespace sphstream::formats {
namespace {

namespace fs = std::filesystem;

double stored(double v, bool dp) { return dp ? v : double(static_cast<float>(v)); }

class ReaderRoundTrip : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("sphstream_roundtrip_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    gen::StiffOptions o;  // the stiff scene: offset 1e9 and h spanning 1e5
    o.n = 3000;
    scene_ = gen::make_stiff(o).batch;
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Reads `paths` and compares every column with the scene, positions at `pos_dp` precision
  // and the other floats at `dp`.
  // `u_name`: the reader's name for InternalEnergy (GADGET-1 readers call the block U).
  void expect_round_trip(const std::vector<std::string>& paths, bool pos_dp, bool dp,
                         const std::string& u_name = "InternalEnergy") {
    ReadOptions ro;
    ro.fields = {u_name};
    SnapshotInfo info;
    const ParticleBatch b = read_snapshot(paths, ro, &info);
    ASSERT_EQ(b.size(), scene_.size());
    EXPECT_EQ(info.count, scene_.size());
    ASSERT_TRUE(b.has_density());
    ASSERT_EQ(b.fields.count(u_name), 1u);
    for (std::size_t i = 0; i < b.size(); ++i) {
      ASSERT_EQ(b.x[i], stored(scene_.x[i], pos_dp)) << i;
      ASSERT_EQ(b.y[i], stored(scene_.y[i], pos_dp)) << i;
      ASSERT_EQ(b.z[i], stored(scene_.z[i], pos_dp)) << i;
      // The file holds H = 2h rounded once; the reader halves it (exact in binary).
      ASSERT_EQ(b.h[i], 0.5 * stored(2.0 * scene_.h[i], dp)) << i;
      ASSERT_EQ(b.mass[i], stored(scene_.mass[i], dp)) << i;
      ASSERT_EQ(b.density[i], stored(scene_.density[i], dp)) << i;
      ASSERT_EQ(b.fields.at(u_name)[i], stored(scene_.fields.at("InternalEnergy")[i], dp)) << i;
    }
  }

  fs::path dir_;
  ParticleBatch scene_;
};

TEST_F(ReaderRoundTrip, GadgetHdf5SingleAndMultiFile) {
  for (int files : {1, 3}) {
    SnapshotWriteOptions o;
    o.files = files;
    const auto paths = write_snapshot((dir_ / "s.hdf5").string(), scene_, o);
    expect_round_trip(paths, true, false);  // Coordinates are float64 in HDF5 always
  }
  SnapshotWriteOptions o;
  o.double_precision = true;
  expect_round_trip(write_snapshot((dir_ / "d.hdf5").string(), scene_, o), true, true);
}

TEST_F(ReaderRoundTrip, Gadget1Float32AndFloat64) {
  SnapshotWriteOptions o;
  o.format = SnapshotFormat::Gadget1;
  o.double_precision = true;
  expect_round_trip(write_snapshot((dir_ / "d.gadget").string(), scene_, o), true, true, "U");
  o.double_precision = false;  // float32: positions at 1e9 round to multiples of 64
  expect_round_trip(write_snapshot((dir_ / "f.gadget").string(), scene_, o), false, false, "U");
}

}  // namespace
}  // namespace sphstream::formats
