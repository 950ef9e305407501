// read(first, n) in pieces must equal one read of everything, for every reader: the real HDF5 and
// GADGET snapshots with all fields, a 2-part HDF5 fixture read one particle at a time, and a
// 2-part raw snapshot; ParticleBatch::append assembles the pieces.
#include <gtest/gtest.h>

#include "formats/raw_format.h"
#include "formats/snapshot_fixture.h"
#include "formats/snapshot_reader.h"

namespace sphstream::formats {
namespace {

void expect_equal(const ParticleBatch& a, const ParticleBatch& b) {
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.y, b.y);
  EXPECT_EQ(a.z, b.z);
  EXPECT_EQ(a.h, b.h);
  EXPECT_EQ(a.mass, b.mass);
  EXPECT_EQ(a.density, b.density);
  EXPECT_EQ(a.fields, b.fields);
}

void check_pieces(const std::vector<std::string>& paths, std::uint64_t piece) {
  ReadOptions opt;
  opt.fields = {"*"};
  const auto reader = open_snapshot(paths, opt);
  const std::uint64_t n = reader->info().count;
  const ParticleBatch whole = reader->read(0, n);
  ParticleBatch pieces;
  for (std::uint64_t first = 0; first < n; first += piece)
    pieces.append(reader->read(first, std::min(piece, n - first)));
  EXPECT_FALSE(whole.fields.empty());
  expect_equal(whole, pieces);
}

TEST(Streaming, RealHdf5InPieces) {
  check_pieces({test::shared_data("gadget2-lcdm-gas-z0.hdf5")}, 1000);
  check_pieces({test::shared_data("gadget2-lcdm-gas-z2.hdf5")}, 4097);
}

TEST(Streaming, RealGadgetInPieces) {
  check_pieces({test::shared_data("phantom-sedov-t0.1.gadget")}, 777);
}

TEST(Streaming, MultiFileHdf5OneByOne) {
  test::TempDir dir;
  std::vector<std::string> parts;
  for (int p = 0; p < 2; ++p) {
    test::H5Fixture f;
    const double n = p == 0 ? 3 : 6;
    f.attributes =
        test::gadget_header({n, 0, 0, 0, 0, 0}, {9, 0, 0, 0, 0, 0}, {0, 0, 0, 0, 0, 0}, 2);
    f.datasets = test::synth_gas_datasets(p == 0 ? 0 : 3, std::size_t(n), H5T_IEEE_F64LE);
    parts.push_back(dir.path("m." + std::to_string(p) + ".hdf5"));
    test::write_h5(parts.back(), f);
  }
  check_pieces(parts, 1);
  check_pieces(parts, 4);
}

TEST(Streaming, MultiFileRaw) {
  test::TempDir dir;
  std::vector<std::string> parts;
  for (int p = 0; p < 2; ++p) {
    ParticleBatch b;
    for (int i = 0; i < 50 + 13 * p; ++i) {
      const double g = 100.0 * p + i;
      b.x.push_back(g);
      b.y.push_back(-g);
      b.z.push_back(2 * g);
      b.h.push_back(1 + g);
      b.mass.push_back(3 + g);
      b.density.push_back(5 + g);
      b.fields["temperature"].push_back(7 + g);
    }
    parts.push_back(dir.path(p == 0 ? "r0" : "r1"));
    write_raw(parts.back(), b);
  }
  check_pieces(parts, 7);
}

}  // namespace
}  // namespace sphstream::formats
