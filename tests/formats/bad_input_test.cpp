// Bad input: every reader must throw formats::InputError whose one-line message names the file,
// the field as it is called in that file, and the FIRST bad index (within that file, among
// particles of the type). Each case plants bad values at known indices (the first one is asserted
// exactly, a later one checks that the first is reported).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "formats/input_error.h"
#include "formats/raw_format.h"
#include "formats/snapshot_fixture.h"
#include "formats/snapshot_reader.h"

namespace sphstream::formats {
namespace {

using test::H5Data;
using test::H5Fixture;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// Expects the message to contain "<file>: <field>[<index>]" (or "<file>: <field>:" when
// index < 0) and to be one line.
void expect_error(const std::string& msg, const std::string& file, const std::string& field,
                  int index) {
  const std::string want =
      file + ": " + field + (index >= 0 ? "[" + std::to_string(index) + "]" : ":");
  EXPECT_NE(msg.find(want), std::string::npos) << "message: " << msg << "\nwanted: " << want;
  EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
}

// A single-file GADGET-HDF5 gas snapshot of 10 particles with `edit` applied to its datasets.
std::string h5_with(const test::TempDir& dir, const std::string& name,
                    const std::function<void(std::vector<H5Data>&)>& edit) {
  H5Fixture f;
  f.attributes =
      test::gadget_header({10, 0, 0, 0, 0, 0}, {10, 0, 0, 0, 0, 0}, {0, 0, 0, 0, 0, 0}, 1);
  f.datasets = test::synth_gas_datasets(0, 10, H5T_IEEE_F32LE);
  edit(f.datasets);
  const std::string path = dir.path(name);
  test::write_h5(path, f);
  return path;
}

std::vector<double>& values(std::vector<H5Data>& ds, const std::string& path) {
  for (H5Data& d : ds)
    if (d.path == path) return d.values;
  throw std::logic_error("no dataset " + path);
}

void remove(std::vector<H5Data>& ds, const std::string& path) {
  std::erase_if(ds, [&](const H5Data& d) { return d.path == path; });
}

std::string read_error(const std::string& path, const ReadOptions& opt = {}) {
  return test::input_error_message([&] { read_snapshot({path}, opt); });
}

TEST(BadInput, Hdf5MissingDatasets) {
  test::TempDir dir;
  std::string p =
      h5_with(dir, "nohsml.hdf5", [](auto& d) { remove(d, "PartType0/SmoothingLength"); });
  expect_error(read_error(p), p, "PartType0/SmoothingLength", -1);
  p = h5_with(dir, "nopos.hdf5", [](auto& d) { remove(d, "PartType0/Coordinates"); });
  expect_error(read_error(p), p, "PartType0/Coordinates", -1);
  // No Masses and MassTable[0] = 0: no mass at all.
  p = h5_with(dir, "nomass.hdf5", [](auto& d) { remove(d, "PartType0/Masses"); });
  expect_error(read_error(p), p, "PartType0/Masses", -1);
}

TEST(BadInput, Hdf5BadValues) {
  test::TempDir dir;
  std::string p = h5_with(dir, "nan.hdf5", [](auto& d) {
    auto& pos = values(d, "PartType0/Coordinates");
    pos[3 * 6 + 1] = kNaN;  // particle 6, y
    pos[3 * 8 + 0] = kInf;  // a later one
  });
  expect_error(read_error(p), p, "PartType0/Coordinates", 6);
  p = h5_with(dir, "inf.hdf5",
              [](auto& d) { values(d, "PartType0/Coordinates")[3 * 4 + 2] = -kInf; });
  expect_error(read_error(p), p, "PartType0/Coordinates", 4);
  p = h5_with(dir, "h0.hdf5", [](auto& d) {
    values(d, "PartType0/SmoothingLength")[2] = 0.0;
    values(d, "PartType0/SmoothingLength")[5] = -1.0;
  });
  expect_error(read_error(p), p, "PartType0/SmoothingLength", 2);
  p = h5_with(dir, "hneg.hdf5", [](auto& d) { values(d, "PartType0/SmoothingLength")[9] = -1.0; });
  expect_error(read_error(p), p, "PartType0/SmoothingLength", 9);
  p = h5_with(dir, "m.hdf5", [](auto& d) { values(d, "PartType0/Masses")[7] = -2.0; });
  expect_error(read_error(p), p, "PartType0/Masses", 7);
  p = h5_with(dir, "rho.hdf5", [](auto& d) { values(d, "PartType0/Density")[1] = 0.0; });
  expect_error(read_error(p), p, "PartType0/Density", 1);
  // A non-finite extra field fails only when it is read.
  p = h5_with(dir, "u.hdf5", [](auto& d) { values(d, "PartType0/InternalEnergy")[3] = kNaN; });
  EXPECT_NO_THROW(read_snapshot({p}));
  ReadOptions opt;
  opt.fields = {"InternalEnergy"};
  expect_error(read_error(p, opt), p, "PartType0/InternalEnergy", 3);
}

TEST(BadInput, IndexIsWithinThePartFile) {
  test::TempDir dir;
  std::vector<std::string> parts;
  for (int p = 0; p < 2; ++p) {
    H5Fixture f;
    f.attributes =
        test::gadget_header({4, 0, 0, 0, 0, 0}, {8, 0, 0, 0, 0, 0}, {0, 0, 0, 0, 0, 0}, 2);
    f.datasets = test::synth_gas_datasets(4 * p, 4, H5T_IEEE_F64LE);
    if (p == 1) values(f.datasets, "PartType0/Masses")[2] = kNaN;  // global particle 6
    parts.push_back(dir.path("s." + std::to_string(p) + ".hdf5"));
    test::write_h5(parts.back(), f);
  }
  const auto reader = open_snapshot(parts);
  EXPECT_NO_THROW(reader->read(0, 6));
  const std::string msg = test::input_error_message([&] { reader->read(5, 3); });
  expect_error(msg, parts[1], "PartType0/Masses", 2);
}

TEST(BadInput, Hdf5TruncatedFile) {
  test::TempDir dir;
  const std::string p = h5_with(dir, "t.hdf5", [](auto&) {});
  std::vector<unsigned char> bytes = test::read_bytes(p);
  bytes.resize(bytes.size() / 2);
  test::write_bytes(p, bytes);
  const std::string msg = read_error(p);
  EXPECT_NE(msg.find(p + ": cannot open as HDF5 (truncated"), std::string::npos) << msg;
}

// The Phantom file with its bytes edited: records HEAD POS VEL ID MASS U RHO HSML, 8-byte floats.
class PhantomEdit : public ::testing::Test {
 protected:
  void SetUp() override {
    bytes_ = test::read_bytes(test::shared_data("phantom-sedov-t0.1.gadget"));
    ASSERT_EQ(bytes_.size(), 3774272u);
  }
  // Byte offset of value i of record r (0 = HEAD).
  std::size_t at(int record, std::size_t i) const {
    std::size_t off = 0;
    for (int k = 0; k < record; ++k) {
      std::uint32_t len;
      std::memcpy(&len, &bytes_[off], 4);
      off += len + 8;
    }
    return off + 4 + (record == 3 ? 4 : 8) * i;
  }
  void set(int record, std::size_t i, double v) { std::memcpy(&bytes_[at(record, i)], &v, 8); }
  std::string write(const std::string& name) {
    const std::string p = dir_.path(name);
    test::write_bytes(p, bytes_);
    return p;
  }
  test::TempDir dir_;
  std::vector<unsigned char> bytes_;
};

TEST_F(PhantomEdit, BadValues) {
  set(1, 3 * 100 + 2, kNaN);  // POS of particle 100, z
  set(1, 3 * 200, kInf);
  std::string p = write("pos.gadget");
  expect_error(read_error(p), p, "POS", 100);
  set(1, 3 * 100 + 2, 0.1);
  set(1, 3 * 200, 0.1);
  set(7, 44927, 0.0);  // HSML of the last particle
  p = write("hsml.gadget");
  expect_error(read_error(p), p, "HSML", 44927);
  set(7, 44927, 0.1);
  set(4, 31, -2.2e-5);  // MASS
  set(4, 32, kNaN);
  p = write("mass.gadget");
  expect_error(read_error(p), p, "MASS", 31);
  set(4, 31, 2.2e-5);
  set(4, 32, 2.2e-5);
  set(6, 5, -1.0);  // RHO
  p = write("rho.gadget");
  expect_error(read_error(p), p, "RHO", 5);
}

TEST_F(PhantomEdit, TruncatedAndBadMarkers) {
  // Cut in the middle of HSML: the HSML record claims more bytes than there are.
  bytes_.resize(at(7, 1000));
  std::string p = write("cut.gadget");
  std::string msg = read_error(p);
  expect_error(msg, p, "HSML", -1);
  EXPECT_NE(msg.find("truncated"), std::string::npos) << msg;
  EXPECT_NE(msg.find("359424 bytes"), std::string::npos) << msg;  // what the record expects

  // Cut right after ID: MASS, U, RHO, HSML are missing altogether.
  SetUp();
  bytes_.resize(at(4, 0) - 4);
  p = write("after_id.gadget");
  msg = read_error(p);
  expect_error(msg, p, "HSML", -1);
  EXPECT_NE(msg.find("missing"), std::string::npos) << msg;

  // A trailing marker of VEL that disagrees with the leading one.
  SetUp();
  const std::size_t vel_end = at(3, 0) - 4 - 4;  // before ID's data and leading marker
  bytes_[vel_end] ^= 0x01;
  p = write("marker.gadget");
  msg = read_error(p);
  expect_error(msg, p, "VEL", -1);
  EXPECT_NE(msg.find("bad record marker"), std::string::npos) << msg;

  // Not a GADGET marker at all.
  SetUp();
  bytes_[1] = 0x02;  // 256 -> 512
  p = write("head.gadget");
  msg = read_error(p);
  EXPECT_NE(msg.find("unknown format"), std::string::npos) << msg;
}

TEST(BadInput, RawBadValuesAndTruncation) {
  test::TempDir dir;
  ParticleBatch b;
  for (int i = 0; i < 20; ++i) {
    b.x.push_back(i);
    b.y.push_back(i);
    b.z.push_back(i);
    b.h.push_back(1);
    b.mass.push_back(1);
  }
  b.y[13] = kNaN;
  b.x[15] = kNaN;
  std::string p = dir.path("pos.sphraw");
  write_raw(p, b);
  expect_error(read_error(p), p, "y", 13);
  b.y[13] = b.x[15] = 1;
  b.h[4] = -0.5;
  p = dir.path("h.sphraw");
  write_raw(p, b);
  expect_error(read_error(p), p, "h", 4);
  b.h[4] = 1;
  b.mass[0] = 0;
  p = dir.path("m.sphraw");
  write_raw(p, b);
  expect_error(read_error(p), p, "mass", 0);
  b.mass[0] = 1;
  p = dir.path("cut.sphraw");
  write_raw(p, b);
  std::vector<unsigned char> bytes = test::read_bytes(p);
  bytes.resize(bytes.size() - 8);  // the mass column loses its last value
  test::write_bytes(p, bytes);
  const std::string msg = read_error(p);
  expect_error(msg, p, "mass", -1);
  EXPECT_NE(msg.find("truncated"), std::string::npos) << msg;
}

}  // namespace
}  // namespace sphstream::formats

namespace sphstream::formats {
namespace {

// Only standard integers and IEEE float32/64 are read: a corrupt file can declare a float of any
// layout, which libhdf5's converter then reads out of bounds (SIGBUS in H5T__bit_copy). A float64
// with an unusual exponent bias stands for those here: valid HDF5, refused before any read.
TEST(BadInputHdf5, NonStandardFloatTypeIsRefusedBeforeReading) {
  test::TempDir dir;
  const hid_t odd = H5Tcopy(H5T_IEEE_F64LE);
  ASSERT_GE(H5Tset_ebias(odd, 1000), 0);
  const std::string path = h5_with(dir, "odd_float.hdf5", [&](std::vector<H5Data>& ds) {
    for (H5Data& d : ds)
      if (d.path == "PartType0/SmoothingLength") d.file_type = odd;
  });
  expect_error(read_error(path), path, "PartType0/SmoothingLength", -1);
  EXPECT_NE(read_error(path).find("integer or IEEE float"), std::string::npos) << read_error(path);
  H5Tclose(odd);
}

// A header's BoxSize must be finite: inf or NaN would reach a store as null and wrap every
// position to NaN.
TEST(BadInputHdf5, BoxSizeNotFinite) {
  test::TempDir dir;
  for (const double box : {kInf, kNaN}) {
    H5Fixture f;
    f.attributes =
        test::gadget_header({10, 0, 0, 0, 0, 0}, {10, 0, 0, 0, 0, 0}, {0, 0, 0, 0, 0, 0}, 1);
    for (test::H5Attr& a : f.attributes)
      if (a.name == "BoxSize") a.values = {box};
    if (std::none_of(f.attributes.begin(), f.attributes.end(),
                     [](const test::H5Attr& a) { return a.name == "BoxSize"; }))
      f.attributes.push_back({"Header", "BoxSize", H5T_IEEE_F64LE, {box}});
    f.datasets = test::synth_gas_datasets(0, 10, H5T_IEEE_F32LE);
    const std::string path = dir.path("box.hdf5");
    test::write_h5(path, f);
    expect_error(read_error(path), path, "Header/BoxSize", -1);
  }
}

}  // namespace
}  // namespace sphstream::formats
