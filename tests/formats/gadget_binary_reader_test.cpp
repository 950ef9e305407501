// GADGET binary reader on fixture files built byte by byte (snapshot_fixture.cpp): format 2 with
// labels, blocks out of order and extra blocks; big-endian format 1 with float32 and 8-byte IDs;
// MASS blocks under mixed massarr; a 2-part snapshot found from part 0. Fixture values are exact
// in float32, so comparisons are exact.
#include <gtest/gtest.h>

#include <algorithm>

#include "formats/input_error.h"
#include "formats/snapshot_fixture.h"
#include "formats/snapshot_reader.h"

namespace sphstream::formats {
namespace {

using test::GadgetBlock;
using test::GadgetFixture;
using test::Synth;

// Per-particle blocks for `ngas` gas particles g = first.. and `nother` further particles (rows
// after the gas in all-type blocks), element size `es`.
std::vector<double> pos_rows(std::size_t first, std::size_t n) {
  std::vector<double> v;
  for (std::size_t i = 0; i < n; ++i) {
    const double g = double(first + i);
    v.insert(v.end(), {Synth::x(g), Synth::y(g), Synth::z(g)});
  }
  return v;
}
template <typename F>
std::vector<double> rows(std::size_t first, std::size_t n, F f) {
  std::vector<double> v;
  for (std::size_t i = 0; i < n; ++i) v.push_back(f(double(first + i)));
  return v;
}

void expect_gas(const ParticleBatch& b, std::size_t first, bool masses_synth) {
  for (std::size_t i = 0; i < b.size(); ++i) {
    const double g = double(first + i);
    ASSERT_EQ(b.x[i], Synth::x(g)) << i;
    ASSERT_EQ(b.y[i], Synth::y(g)) << i;
    ASSERT_EQ(b.z[i], Synth::z(g)) << i;
    ASSERT_EQ(b.h[i], Synth::support(g) / 2) << i;  // HSML is the support radius
    ASSERT_EQ(b.density[i], Synth::rho(g)) << i;
    if (masses_synth) {
      ASSERT_EQ(b.mass[i], Synth::mass(g)) << i;
    }
  }
}

TEST(GadgetBinary, Format2LabelsOrderAndExtraBlocks) {
  // 4 gas (individual masses) + 2 dark matter (massarr 2.0): MASS holds the 4 gas entries only.
  GadgetFixture g;
  g.format = 2;
  g.npart = g.npart_total = {4, 2, 0, 0, 0, 0};
  g.massarr = {0, 2.0, 0, 0, 0, 0};
  g.box_size = 20;
  std::vector<double> pos = pos_rows(0, 4);
  pos.insert(pos.end(), {9, 9, 9, 8, 8, 8});
  std::vector<double> bfld;
  for (int i = 0; i < 4; ++i) bfld.insert(bfld.end(), {double(i), 10.0 + i, 20.0 + i});
  g.blocks = {{"HSML", 4, false, rows(0, 4, Synth::support)},  // out of the format-1 order
              {"POS", 4, false, pos},
              {"VEL", 4, false, std::vector<double>(18, 1.5)},
              {"ID", 4, true, {11, 12, 13, 14, 15, 16}},
              {"MASS", 4, false, rows(0, 4, Synth::mass)},
              {"U", 4, false, rows(0, 4, Synth::u)},
              {"RHO", 4, false, rows(0, 4, Synth::rho)},
              {"POT", 4, false, {-1, -2, -3, -4, -5, -6}},  // extra, all types
              {"BFLD", 4, false, bfld}};                    // extra, gas, 3 components
  test::TempDir dir;
  test::write_bytes(dir.path("snap2"), test::gadget_bytes(g));
  ReadOptions opt;
  opt.fields = {"*"};
  SnapshotInfo info;
  const ParticleBatch b = read_snapshot({dir.path("snap2")}, opt, &info);
  EXPECT_EQ(info.format, "gadget2");
  EXPECT_EQ(info.box_size, 20.0);
  ASSERT_EQ(b.size(), 4u);
  expect_gas(b, 0, true);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(b.fields.at("U")[i], Synth::u(double(i)));
    EXPECT_EQ(b.fields.at("ID")[i], 11.0 + double(i));
    EXPECT_EQ(b.fields.at("VEL.z")[i], 1.5);
    EXPECT_EQ(b.fields.at("POT")[i], -1.0 - double(i));
    EXPECT_EQ(b.fields.at("BFLD.y")[i], 10.0 + double(i));
  }
  EXPECT_EQ(b.fields.size(), 9u);  // VEL.xyz ID U POT BFLD.xyz
}

TEST(GadgetBinary, BigEndianFormat1Float32MixedMassarr) {
  // 3 gas and 2 type-1 with individual masses, 2 type-2 with massarr 7.5: MASS holds 3 + 2 rows.
  GadgetFixture g;
  g.big_endian = true;
  g.npart = g.npart_total = {3, 2, 2, 0, 0, 0};
  g.massarr = {0, 0, 7.5, 0, 0, 0};
  std::vector<double> pos = pos_rows(0, 3);
  pos.insert(pos.end(), 12, 4.0);
  std::vector<double> mass = rows(0, 3, Synth::mass);
  mass.insert(mass.end(), {100, 200});
  g.blocks = {{"", 4, false, pos},
              {"", 4, false, std::vector<double>(21, 0.5)},
              {"", 8, true, {1, 2, 3, 4, 5, 6, double(1ull << 40)}},
              {"", 4, false, mass},
              {"", 4, false, rows(0, 3, Synth::u)},
              {"", 4, false, rows(0, 3, Synth::rho)},
              {"", 4, false, rows(0, 3, Synth::support)}};
  test::TempDir dir;
  test::write_bytes(dir.path("be1"), test::gadget_bytes(g));
  ReadOptions opt;
  opt.fields = {"ID", "VEL.x"};
  SnapshotInfo info;
  const ParticleBatch b = read_snapshot({dir.path("be1")}, opt, &info);
  EXPECT_EQ(info.format, "gadget1");
  EXPECT_NE(info.hsml_convention.find("h = H/2"), std::string::npos);
  ASSERT_EQ(b.size(), 3u);
  expect_gas(b, 0, true);
  EXPECT_EQ(b.fields.at("ID")[2], 3.0);
  EXPECT_EQ(b.fields.at("VEL.x")[0], 0.5);
  EXPECT_EQ(b.fields.size(), 2u);

  // Type 1 has no HSML (gas only): a clear error naming the block.
  opt.particle_type = 1;
  opt.fields = {};
  const std::string msg = test::input_error_message([&] { open_snapshot({dir.path("be1")}, opt); });
  EXPECT_NE(msg.find("HSML"), std::string::npos) << msg;
  EXPECT_NE(msg.find("type 1"), std::string::npos) << msg;
}

TEST(GadgetBinary, GasMassFromHeaderWhileMassBlockHoldsOtherTypes) {
  // Gas massarr 1.25; type 1 individual masses: MASS holds only the 2 type-1 rows, and the
  // format-1 block order still has MASS before U RHO HSML.
  GadgetFixture g;
  g.npart = g.npart_total = {3, 2, 0, 0, 0, 0};
  g.massarr = {1.25, 0, 0, 0, 0, 0};
  std::vector<double> pos = pos_rows(0, 3);
  pos.insert(pos.end(), 6, 1.0);
  g.blocks = {{"", 8, false, pos},
              {"", 8, false, std::vector<double>(15, 0.0)},
              {"", 4, true, {1, 2, 3, 4, 5}},
              {"", 8, false, {3.0, 4.0}},
              {"", 8, false, rows(0, 3, Synth::u)},
              {"", 8, false, rows(0, 3, Synth::rho)},
              {"", 8, false, rows(0, 3, Synth::support)}};
  test::TempDir dir;
  test::write_bytes(dir.path("mix"), test::gadget_bytes(g));
  const ParticleBatch b = read_snapshot({dir.path("mix")});
  ASSERT_EQ(b.size(), 3u);
  expect_gas(b, 0, false);
  for (const double m : b.mass) EXPECT_EQ(m, 1.25);
}

GadgetFixture gas_part(std::size_t first, std::size_t n, std::uint32_t total, int num_files) {
  GadgetFixture g;
  g.npart = {std::uint32_t(n), 0, 0, 0, 0, 0};
  g.npart_total = {total, 0, 0, 0, 0, 0};
  g.num_files = num_files;
  g.blocks = {{"", 4, false, pos_rows(first, n)},
              {"", 4, false, std::vector<double>(3 * n, 0.0)},
              {"", 4, true, rows(first, n, [](double x) { return x; })},
              {"", 4, false, rows(first, n, Synth::mass)},
              {"", 4, false, rows(first, n, Synth::u)},
              {"", 4, false, rows(first, n, Synth::rho)},
              {"", 4, false, rows(first, n, Synth::support)}};
  return g;
}

TEST(GadgetBinary, MultiFileFromPartZero) {
  test::TempDir dir;
  test::write_bytes(dir.path("snap_010.0"), test::gadget_bytes(gas_part(0, 3, 8, 2)));
  const std::string missing =
      test::input_error_message([&] { open_snapshot({dir.path("snap_010.0")}); });
  EXPECT_NE(missing.find(dir.path("snap_010.1")), std::string::npos) << missing;

  test::write_bytes(dir.path("snap_010.1"), test::gadget_bytes(gas_part(3, 5, 8, 2)));
  const auto reader = open_snapshot({dir.path("snap_010.0")});
  ASSERT_EQ(reader->info().files.size(), 2u);
  EXPECT_EQ(reader->info().count, 8u);
  expect_gas(reader->read(0, 8), 0, true);
  expect_gas(reader->read(2, 4), 2, true);  // spans the part boundary

  test::write_bytes(dir.path("snap_010.1"), test::gadget_bytes(gas_part(3, 4, 8, 2)));
  const std::string short_total =
      test::input_error_message([&] { open_snapshot({dir.path("snap_010.0")}); });
  EXPECT_NE(short_total.find("npartTotal[0]"), std::string::npos) << short_total;
  EXPECT_NE(short_total.find("adds up to 7"), std::string::npos) << short_total;
}

// POS, HSML and MASS of our byte order are mapped where they lie: float32 and float64 blocks,
// the gas rows of blocks that hold other types too, masses from the header or the MASS block,
// and every part of a 2-file snapshot; a snapshot of the other byte order is read, not mapped.
TEST(GadgetBinaryMap, BlocksOfOurByteOrderAreReadWhereTheyLie) {
  test::TempDir dir;
  for (const int es : {4, 8}) {
    // 3 gas (MASS rows 0-2) and 2 type-1 particles after them in POS and MASS.
    GadgetFixture g;
    g.npart = g.npart_total = {3, 2, 0, 0, 0, 0};
    std::vector<double> pos = pos_rows(0, 3), mass = rows(0, 3, Synth::mass);
    pos.insert(pos.end(), 6, 1.0);
    mass.insert(mass.end(), {100, 200});
    g.blocks = {{"", es, false, pos},
                {"", es, false, std::vector<double>(15, 0.0)},
                {"", 4, true, {1, 2, 3, 4, 5}},
                {"", es, false, mass},
                {"", es, false, rows(0, 3, Synth::u)},
                {"", es, false, rows(0, 3, Synth::rho)},
                {"", es, false, rows(0, 3, Synth::support)}};
    test::write_bytes(dir.path("le"), test::gadget_bytes(g));
    test::expect_mapped_as_read(*open_snapshot({dir.path("le")}), 1);
    g.big_endian = true;
    test::write_bytes(dir.path("be"), test::gadget_bytes(g));
    const auto big = open_snapshot({dir.path("be")});
    EXPECT_FALSE(big->map().has_value());
    EXPECT_EQ(big->read(0, 3).size(), 3u);  // and read as before
  }
  GadgetFixture header_mass = gas_part(0, 5, 5, 1);
  header_mass.massarr = {1.25, 0, 0, 0, 0, 0};
  header_mass.blocks.erase(header_mass.blocks.begin() + 3);  // no MASS block
  test::write_bytes(dir.path("massarr"), test::gadget_bytes(header_mass));
  test::expect_mapped_as_read(*open_snapshot({dir.path("massarr")}), 1);

  test::write_bytes(dir.path("snap.0"), test::gadget_bytes(gas_part(0, 3, 8, 2)));
  test::write_bytes(dir.path("snap.1"), test::gadget_bytes(gas_part(3, 5, 8, 2)));
  test::expect_mapped_as_read(*open_snapshot({dir.path("snap.0")}), 2);
}

TEST(GadgetBinaryMap, ABadValueIsRefusedAsReadRefusesIt) {
  test::TempDir dir;
  GadgetFixture g = gas_part(0, 40, 40, 1);
  g.blocks[6].values[17] = -1.0;  // HSML
  test::write_bytes(dir.path("bad"), test::gadget_bytes(g));
  const auto reader = open_snapshot({dir.path("bad")});
  const std::string read = test::input_error_message([&] { reader->read(0, 40); });
  const std::string mapped = test::input_error_message([&] { reader->map(); });
  EXPECT_NE(read.find("HSML"), std::string::npos) << read;
  EXPECT_NE(read.find("17"), std::string::npos) << read;
  EXPECT_EQ(mapped, read);
}

}  // namespace
}  // namespace sphstream::formats
