// SnapshotReader::map on HDF5 snapshots (formats/hdf5_reader.cpp): positions, h and masses read
// where they lie equal what read() returns, value for value, for contiguous float32 and float64
// datasets and a multi-file snapshot; chunked (deflated) and big-endian datasets are not mapped
// (nullopt: the caller reads); a bad value is refused as read() refuses it.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "formats/input_error.h"
#include "formats/snapshot_fixture.h"
#include "formats/snapshot_reader.h"

namespace sphstream::formats {
namespace {

using test::H5Fixture;

// Part p of a snapshot of `files` parts holding `n` synthetic particles each.
H5Fixture synth_part(std::size_t p, std::size_t n, int files, hid_t type, std::size_t chunk = 0) {
  H5Fixture f;
  const double total = double(n) * files;
  f.attributes = test::gadget_header({double(n), 0, 0, 0, 0, 0}, {total, 0, 0, 0, 0, 0},
                                     {0, 0, 0, 0, 0, 0}, files);
  f.datasets = test::synth_gas_datasets(p * n, n, type);
  for (auto& d : f.datasets) d.chunk_rows = chunk;
  return f;
}

TEST(Hdf5Map, ContiguousDatasetsAreReadWhereTheyLie) {
  test::TempDir dir;
  for (const hid_t type : {H5T_IEEE_F32LE, H5T_IEEE_F64LE}) {
    const std::string path = dir.path("snap.hdf5");
    test::write_h5(path, synth_part(0, 3000, 1, type));
    ReadOptions options;
    options.density = false;
    const auto reader = open_snapshot({path}, options);
    test::expect_mapped_as_read(*reader, 1);
  }
}

TEST(Hdf5Map, EveryPartFileOfASnapshot) {
  test::TempDir dir;
  const std::string p0 = dir.path("snap.0.hdf5"), p1 = dir.path("snap.1.hdf5");
  test::write_h5(p0, synth_part(0, 700, 2, H5T_IEEE_F32LE));
  test::write_h5(p1, synth_part(1, 700, 2, H5T_IEEE_F32LE));
  const auto reader = open_snapshot({p0});
  test::expect_mapped_as_read(*reader, 2);
}

TEST(Hdf5Map, ChunkedOrForeignByteOrderDatasetsAreRead) {
  test::TempDir dir;
  const std::string chunked = dir.path("chunked.hdf5"), big = dir.path("big.hdf5");
  test::write_h5(chunked, synth_part(0, 3000, 1, H5T_IEEE_F32LE, 512));
  test::write_h5(big, synth_part(0, 3000, 1, H5T_IEEE_F32BE));
  for (const std::string& path : {chunked, big}) {
    const auto reader = open_snapshot({path});
    EXPECT_FALSE(reader->map().has_value()) << path;
    EXPECT_EQ(reader->read(0, 3000).size(), 3000u) << path;  // and read as before
  }
}

TEST(Hdf5Map, ABadValueIsRefusedAsReadRefusesIt) {
  test::TempDir dir;
  const std::string path = dir.path("bad.hdf5");
  H5Fixture f = synth_part(0, 3000, 1, H5T_IEEE_F32LE);
  for (auto& d : f.datasets)
    if (d.path == "PartType0/SmoothingLength") d.values[1234] = -1.0;
  test::write_h5(path, f);
  const auto reader = open_snapshot({path});
  const std::string read = test::input_error_message([&] { reader->read(0, 3000); });
  const std::string mapped = test::input_error_message([&] { reader->map(); });
  EXPECT_NE(read.find("PartType0/SmoothingLength"), std::string::npos) << read;
  EXPECT_NE(read.find("1234"), std::string::npos) << read;
  EXPECT_EQ(mapped, read);
}

}  // namespace
}  // namespace sphstream::formats
