// HDF5 reader on small fixture files written with the HDF5 C API: a 2-part GADGET snapshot (read
// spanning the part boundary, siblings found from part 0, count checks), the MassTable fallback,
// SWIFT's SmoothingLengths with kernel gamma, the EAGLE layout, field selection. All fixture
// values are exactly representable, so the comparisons are exact.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "formats/input_error.h"
#include "formats/snapshot_fixture.h"
#include "formats/snapshot_reader.h"

namespace sphstream::formats {
namespace {

using test::H5Attr;
using test::H5Data;
using test::H5Fixture;
using test::Synth;

// Part p of a 2-part snapshot: 5 gas + 3 dark matter in part 0, 7 gas in part 1.
H5Fixture two_part(int p, double total_gas = 12) {
  const std::size_t first = p == 0 ? 0 : 5, n = p == 0 ? 5 : 7;
  H5Fixture f;
  f.attributes = test::gadget_header({double(n), p == 0 ? 3.0 : 0.0, 0, 0, 0, 0},
                                     {total_gas, 3, 0, 0, 0, 0}, {0, 2.0, 0, 0, 0, 0}, 2, 100.0);
  f.datasets = test::synth_gas_datasets(first, n, H5T_IEEE_F64LE);
  if (p == 0)
    f.datasets.push_back({"PartType1/Coordinates", H5T_IEEE_F32LE, 3, {0, 0, 0, 1, 1, 1, 2, 2, 2}});
  return f;
}

void expect_synth(const ParticleBatch& b, std::size_t first_global) {
  for (std::size_t i = 0; i < b.size(); ++i) {
    const double g = static_cast<double>(first_global + i);
    ASSERT_EQ(b.x[i], Synth::x(g)) << i;
    ASSERT_EQ(b.y[i], Synth::y(g)) << i;
    ASSERT_EQ(b.z[i], Synth::z(g)) << i;
    ASSERT_EQ(b.h[i], Synth::support(g) / 2) << i;
    ASSERT_EQ(b.density[i], Synth::rho(g)) << i;
    ASSERT_EQ(b.mass[i], Synth::mass(g)) << i;
  }
}

TEST(Hdf5Reader, MultiFileReadSpansBoundary) {
  test::TempDir dir;
  const std::string p0 = dir.path("snap_003.0.hdf5"), p1 = dir.path("snap_003.1.hdf5");
  test::write_h5(p0, two_part(0));
  test::write_h5(p1, two_part(1));
  const auto reader = open_snapshot({p0, p1});
  EXPECT_EQ(reader->info().count, 12u);
  EXPECT_EQ(reader->info().format, "gadget-hdf5");
  EXPECT_EQ(reader->info().box_size, 100.0);
  expect_synth(reader->read(0, 12), 0);
  const ParticleBatch mid = reader->read(3, 6);  // 2 from part 0, 4 from part 1
  ASSERT_EQ(mid.size(), 6u);
  expect_synth(mid, 3);
  EXPECT_EQ(reader->read(12, 0).size(), 0u);
  EXPECT_THROW(reader->read(10, 3), std::out_of_range);
}

TEST(Hdf5Reader, FindsSiblingsFromPartZero) {
  test::TempDir dir;
  const std::string p0 = dir.path("snap.0.hdf5");
  test::write_h5(p0, two_part(0));
  const std::string msg = test::input_error_message([&] { open_snapshot({p0}); });
  EXPECT_NE(msg.find(p0), std::string::npos) << msg;
  EXPECT_NE(msg.find("NumFilesPerSnapshot"), std::string::npos) << msg;
  EXPECT_NE(msg.find(dir.path("snap.1.hdf5")), std::string::npos) << msg;  // the missing one

  test::write_h5(dir.path("snap.1.hdf5"), two_part(1));
  SnapshotInfo info;
  const ParticleBatch b = read_snapshot({p0}, {}, &info);
  ASSERT_EQ(info.files.size(), 2u);
  EXPECT_EQ(info.files[1], dir.path("snap.1.hdf5"));
  ASSERT_EQ(b.size(), 12u);
  expect_synth(b, 0);
}

TEST(Hdf5Reader, TotalCountsChecked) {
  test::TempDir dir;
  const std::string p0 = dir.path("s.0.hdf5"), p1 = dir.path("s.1.hdf5");
  test::write_h5(p0, two_part(0, 13));
  test::write_h5(p1, two_part(1, 13));
  std::string msg = test::input_error_message([&] { open_snapshot({p0, p1}); });
  EXPECT_NE(msg.find("Header/NumPart_Total[0]"), std::string::npos) << msg;
  EXPECT_NE(msg.find("13"), std::string::npos) << msg;
  EXPECT_NE(msg.find("12"), std::string::npos) << msg;

  // NumPart_Total_HighWord counts in units of 2^32: total 2^32 + 12 != 12.
  H5Fixture f0 = two_part(0);
  for (H5Attr& a : f0.attributes)
    if (a.name == "NumPart_Total_HighWord") a.values[0] = 1;
  test::write_h5(p0, f0);
  test::write_h5(p1, two_part(1));
  msg = test::input_error_message([&] { open_snapshot({p0, p1}); });
  EXPECT_NE(msg.find("4294967308"), std::string::npos) << msg;

  // Three files given for a 2-file snapshot.
  test::write_h5(p0, two_part(0));
  msg = test::input_error_message([&] { open_snapshot({p0, p1, p1}); });
  EXPECT_NE(msg.find("NumFilesPerSnapshot"), std::string::npos) << msg;
}

TEST(Hdf5Reader, MassTableWhenNoMasses) {
  test::TempDir dir;
  H5Fixture f;
  f.attributes =
      test::gadget_header({4, 0, 0, 0, 0, 0}, {4, 0, 0, 0, 0, 0}, {3.5, 0, 0, 0, 0, 0}, 1);
  for (const H5Data& d : test::synth_gas_datasets(0, 4, H5T_IEEE_F32LE))
    if (d.path != "PartType0/Masses" && d.path != "PartType0/Density") f.datasets.push_back(d);
  test::write_h5(dir.path("m.hdf5"), f);
  const ParticleBatch b = read_snapshot({dir.path("m.hdf5")});
  ASSERT_EQ(b.size(), 4u);
  for (const double m : b.mass) EXPECT_EQ(m, 3.5);
  EXPECT_FALSE(b.has_density());  // a missing Density is allowed
  EXPECT_EQ(b.column("Density"), nullptr);
  EXPECT_EQ(b.x[3], Synth::x(3));
}

TEST(Hdf5Reader, SwiftSmoothingLengthsWithKernelGamma) {
  test::TempDir dir;
  const double gamma = 1.936492;  // Wendland C2
  const std::vector<double> hs = {0.5, 0.75, 1.0};
  H5Fixture f;
  f.attributes = {{"Header", "NumPart_ThisFile", H5T_STD_I64LE, {3, 0, 0, 0, 0, 0, 0}},
                  {"Header", "NumPart_Total", H5T_STD_I64LE, {3, 0, 0, 0, 0, 0, 0}},
                  {"Header", "NumPart_Total_HighWord", H5T_STD_I64LE, {0, 0, 0, 0, 0, 0, 0}},
                  {"Header", "NumFilesPerSnapshot", H5T_STD_I32LE, {1}},
                  {"Header", "BoxSize", H5T_IEEE_F64LE, {10, 10, 10}},
                  {"Header", "Redshift", H5T_IEEE_F64LE, {0.5}},
                  {"HydroScheme", "Kernel gamma", H5T_IEEE_F32LE, {gamma}}};
  f.datasets = {{"PartType0/Coordinates", H5T_IEEE_F64LE, 3, {1e9 + 0.125, 2, 3, 4, 5, 6, 7, 8, 9}},
                {"PartType0/SmoothingLengths", H5T_IEEE_F32LE, 1, hs},
                {"PartType0/Densities", H5T_IEEE_F32LE, 1, {1, 2, 3}},
                {"PartType0/Masses", H5T_IEEE_F32LE, 1, {4, 5, 6}},
                {"PartType0/Temperatures", H5T_IEEE_F32LE, 1, {100, 200, 300}}};
  test::write_h5(dir.path("swift.hdf5"), f);
  ReadOptions opt;
  opt.fields = {"Temperatures"};
  SnapshotInfo info;
  const ParticleBatch b = read_snapshot({dir.path("swift.hdf5")}, opt, &info);
  EXPECT_EQ(info.format, "swift-hdf5");
  EXPECT_EQ(info.box_size, 10.0);
  EXPECT_EQ(info.redshift, 0.5);
  EXPECT_NE(info.hsml_convention.find("1.93649"), std::string::npos) << info.hsml_convention;
  // The attribute is float32 on disk: gamma as the reader sees it is float(gamma).
  const double g32 = double(float(gamma));
  ASSERT_EQ(b.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_DOUBLE_EQ(b.h[i], g32 * hs[i] / 2);  // 4 ulp
  EXPECT_EQ(b.x[0], 1e9 + 0.125);  // positions stay double
  EXPECT_EQ(b.density[2], 3.0);
  EXPECT_EQ(b.mass[1], 5.0);
  EXPECT_EQ(b.fields.at("Temperatures")[1], 200.0);

  // Without "Kernel gamma" the cubic spline's 1.825742 is used.
  f.attributes.pop_back();
  f.groups = {"HydroScheme"};
  test::write_h5(dir.path("swift2.hdf5"), f);
  const ParticleBatch c = read_snapshot({dir.path("swift2.hdf5")}, {}, &info);
  EXPECT_EQ(info.format, "swift-hdf5");
  for (std::size_t i = 0; i < 3; ++i) EXPECT_DOUBLE_EQ(c.h[i], 1.825742 * hs[i] / 2);
}

TEST(Hdf5Reader, EagleLayout) {
  test::TempDir dir;
  H5Fixture f;
  f.groups = {"Constants", "RuntimePars"};
  f.attributes = test::gadget_header({4, 0, 0, 0, 0, 0}, {4, 0, 0, 0, 0, 0}, {0, 0, 0, 0, 0, 0}, 1);
  for (H5Data d : test::synth_gas_datasets(0, 4, H5T_IEEE_F32LE)) {
    if (d.path == "PartType0/Masses") d.path = "PartType0/Mass";  // EAGLE's name
    f.datasets.push_back(d);
  }
  test::write_h5(dir.path("eagle.hdf5"), f);
  SnapshotInfo info;
  const ParticleBatch b = read_snapshot({dir.path("eagle.hdf5")}, {}, &info);
  EXPECT_EQ(info.format, "eagle-hdf5");
  EXPECT_NE(info.hsml_convention.find("h = H/2"), std::string::npos);
  ASSERT_EQ(b.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(b.mass[i], Synth::mass(double(i)));
    EXPECT_EQ(b.h[i], Synth::support(double(i)) / 2);
  }
}

TEST(Hdf5Reader, FieldSelection) {
  test::TempDir dir;
  test::write_h5(dir.path("a.0.hdf5"), two_part(0));
  test::write_h5(dir.path("a.1.hdf5"), two_part(1));
  ReadOptions opt;
  opt.fields = {"Velocities.y", "InternalEnergy", "SmoothingLength"};
  const ParticleBatch b = read_snapshot({dir.path("a.0.hdf5")}, opt);
  ASSERT_EQ(b.fields.size(), 2u);  // SmoothingLength is the core column h
  for (std::size_t i = 0; i < b.size(); ++i) {
    EXPECT_EQ(b.fields.at("Velocities.y")[i], -double(i));
    EXPECT_EQ(b.fields.at("InternalEnergy")[i], Synth::u(double(i)));
  }
  opt.fields = {"Nonexistent"};
  const std::string msg =
      test::input_error_message([&] { open_snapshot({dir.path("a.0.hdf5")}, opt); });
  EXPECT_NE(msg.find("PartType0/Nonexistent"), std::string::npos) << msg;
  EXPECT_NE(msg.find("Velocities.x"), std::string::npos) << msg;  // lists what there is
}

// ReadOptions::density = false leaves the density unread in every format that has one (the
// column mode of the density field needs none), and changes nothing else.
TEST(SnapshotReaders, DensityLeftUnreadWhenNotWanted) {
  const std::string data = SPHSTREAM_SHARED_DATA;
  for (const std::string& file :
       {data + "/gadget2-lcdm-gas-z0.hdf5", data + "/phantom-sedov-t0.1.gadget"}) {
    const ParticleBatch with = read_snapshot({file}, ReadOptions{});
    ReadOptions opt;
    opt.density = false;
    const ParticleBatch without = read_snapshot({file}, opt);
    ASSERT_TRUE(with.has_density()) << file;
    EXPECT_FALSE(without.has_density()) << file;
    EXPECT_EQ(without.x, with.x) << file;
    EXPECT_EQ(without.h, with.h) << file;
    EXPECT_EQ(without.mass, with.mass) << file;
  }
}

// The reader reads each dataset in the file's precision and converts on threads: values stored
// in 4-byte floats, big-endian floats and 2-byte integers come through float, wider ones
// (4- and 8-byte integers, doubles) through double, so none loses a bit: 2^24 + 1 and 1e300 are
// not floats.
TEST(Hdf5Reader, StoredPrecisionKept) {
  test::TempDir dir;
  H5Fixture f;
  f.attributes = test::gadget_header({3, 0, 0, 0, 0, 0}, {3, 0, 0, 0, 0, 0}, {0, 0, 0, 0, 0, 0}, 1);
  const double big = 16777217.0;  // 2^24 + 1
  f.datasets = {{"PartType0/Coordinates", H5T_IEEE_F32BE, 3, {0.5, -1.25, 3, 4, 5, 6, 7, 8, 9}},
                {"PartType0/SmoothingLength", H5T_IEEE_F32LE, 1, {0.25, 0.5, 1.0}},
                {"PartType0/Masses", H5T_IEEE_F64LE, 1, {1e300, 0.1, 2}},
                {"PartType0/Density", H5T_IEEE_F64LE, 1, {1, 2, 3}},
                {"PartType0/Small", H5T_STD_I16LE, 1, {-32768, 7, 32767}},
                {"PartType0/Wide", H5T_STD_U32LE, 1, {big, 4294967295.0, 0}},
                {"PartType0/Wider", H5T_STD_I64LE, 1, {-big, 1, 9007199254740992.0}}};
  test::write_h5(dir.path("types.hdf5"), f);
  ReadOptions opt;
  opt.fields = {"Small", "Wide", "Wider"};
  const ParticleBatch b = read_snapshot({dir.path("types.hdf5")}, opt);
  ASSERT_EQ(b.size(), 3u);
  EXPECT_EQ(b.x[0], 0.5);
  EXPECT_EQ(b.y[0], -1.25);
  EXPECT_EQ(b.z[2], 9.0);
  EXPECT_EQ(b.h[2], 0.5);  // GADGET's support radius halved
  EXPECT_EQ(b.mass[0], 1e300);
  EXPECT_EQ(b.mass[1], 0.1);
  EXPECT_EQ(b.fields.at("Small")[0], -32768.0);
  EXPECT_EQ(b.fields.at("Small")[2], 32767.0);
  EXPECT_EQ(b.fields.at("Wide")[0], big);
  EXPECT_EQ(b.fields.at("Wide")[1], 4294967295.0);
  EXPECT_EQ(b.fields.at("Wider")[0], -big);
  EXPECT_EQ(b.fields.at("Wider")[2], 9007199254740992.0);
}

// Conversion and validation run on threads; the first bad value named is still the serial
// scan's: of 300000 particles, the smoothing lengths at 299999 and 150001 are NaN.
TEST(Hdf5Reader, FirstBadIndexOfALargeRead) {
  test::TempDir dir;
  const std::size_t n = 300000;
  H5Fixture f;
  f.attributes = test::gadget_header({double(n), 0, 0, 0, 0, 0}, {double(n), 0, 0, 0, 0, 0},
                                     {1.0, 0, 0, 0, 0, 0}, 1);
  std::vector<double> pos(3 * n, 1.0), hsml(n, 0.5);
  hsml[299999] = hsml[150001] = std::nan("");
  f.datasets = {{"PartType0/Coordinates", H5T_IEEE_F32LE, 3, pos},
                {"PartType0/SmoothingLength", H5T_IEEE_F32LE, 1, hsml}};
  test::write_h5(dir.path("bad.hdf5"), f);
  const std::string msg =
      test::input_error_message([&] { read_snapshot({dir.path("bad.hdf5")}, {}); });
  EXPECT_NE(msg.find("150001"), std::string::npos) << msg;
  EXPECT_EQ(msg.find("299999"), std::string::npos) << msg;
}

// Columns go through a scratch block of 65536 rows (or a multiple of the chunks' rows): reads
// longer than a block, starting and ending inside blocks, of contiguous and chunked (deflated)
// datasets of several widths, give every value exactly.
TEST(Hdf5Reader, ReadsInBlocksExactly) {
  test::TempDir dir;
  const std::size_t n = 150001;
  H5Fixture f;
  f.attributes = test::gadget_header({double(n), 0, 0, 0, 0, 0}, {double(n), 0, 0, 0, 0, 0},
                                     {0, 0, 0, 0, 0, 0}, 1);
  std::vector<double> pos(3 * n), hsml(n), mass(n), rho(n);
  for (std::size_t i = 0; i < n; ++i) {
    for (int c = 0; c < 3; ++c) pos[3 * i + c] = double(i) + 0.25 * c;  // exact in double
    hsml[i] = 1.0 + double(i % 4096) / 8;                               // exact in float
    mass[i] = double(i % 1000) + 0.5;
    rho[i] = double(i + 1) * 0.125;
  }
  f.datasets = {{"PartType0/Coordinates", H5T_IEEE_F64LE, 3, pos, 40000},
                {"PartType0/SmoothingLength", H5T_IEEE_F32LE, 1, hsml},
                {"PartType0/Masses", H5T_IEEE_F32LE, 1, mass, 1000},
                {"PartType0/Density", H5T_IEEE_F64LE, 1, rho, 70000}};
  test::write_h5(dir.path("blocks.hdf5"), f);
  const auto reader = open_snapshot({dir.path("blocks.hdf5")}, {});
  for (const auto& [first, count] : {std::pair<std::size_t, std::size_t>{0, n}, {70001, 65537}}) {
    const ParticleBatch b = reader->read(first, count);
    ASSERT_EQ(b.size(), count);
    for (std::size_t k = 0; k < count; ++k) {
      const std::size_t i = first + k;
      ASSERT_EQ(b.x[k], pos[3 * i]) << i;
      ASSERT_EQ(b.y[k], pos[3 * i + 1]) << i;
      ASSERT_EQ(b.z[k], pos[3 * i + 2]) << i;
      ASSERT_EQ(b.h[k], hsml[i] / 2) << i;  // GADGET's support radius halved
      ASSERT_EQ(b.mass[k], mass[i]) << i;
      ASSERT_EQ(b.density[k], rho[i]) << i;
    }
  }
}

TEST(Hdf5Reader, FormatSniffedNotFromExtension) {
  test::TempDir dir;
  H5Fixture f = two_part(0, 5);
  for (H5Attr& a : f.attributes)
    if (a.name == "NumFilesPerSnapshot") a.values = {1};
  test::write_h5(dir.path("looks_like.gadget"), f);
  EXPECT_EQ(open_snapshot({dir.path("looks_like.gadget")})->info().format, "gadget-hdf5");
  test::write_bytes(dir.path("junk.hdf5"), {'n', 'o', 't', ' ', 'a', ' ', 's', 'n', 'a', 'p'});
  const std::string msg =
      test::input_error_message([&] { open_snapshot({dir.path("junk.hdf5")}); });
  EXPECT_NE(msg.find("unknown format"), std::string::npos) << msg;
  EXPECT_NE(msg.find("junk.hdf5"), std::string::npos) << msg;
}

}  // namespace
}  // namespace sphstream::formats
