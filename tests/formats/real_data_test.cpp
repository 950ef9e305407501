// The readers against the real snapshots of tests/data (see its README.md): GADGET-2 HDF5
// (z = 0 and z = 2) and the Phantom Sedov blast written by SPLASH as GADGET format 1 with 8-byte
// floats. Values are compared with an independent read: the HDF5 C API for the HDF5 files and
// plain byte parsing for the GADGET file.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cstring>

#include "formats/input_error.h"
#include "formats/snapshot_fixture.h"
#include "formats/snapshot_reader.h"

namespace sphstream::formats {
namespace {

using test::shared_data;

// Dataset `path` of `file` as float32 values, read with the plain HDF5 C API.
std::vector<float> h5_floats(const std::string& file, const std::string& path) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  const hid_t d = H5Dopen2(f, path.c_str(), H5P_DEFAULT);
  const hid_t s = H5Dget_space(d);
  std::vector<float> v(static_cast<std::size_t>(H5Sget_simple_extent_npoints(s)));
  H5Dread(d, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Sclose(s);
  H5Dclose(d);
  H5Fclose(f);
  return v;
}

std::vector<double> h5_attribute(const std::string& file, const char* name) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  const hid_t a = H5Aopen_by_name(f, "Header", name, H5P_DEFAULT, H5P_DEFAULT);
  const hid_t s = H5Aget_space(a);
  std::vector<double> v(static_cast<std::size_t>(H5Sget_simple_extent_npoints(s)));
  H5Aread(a, H5T_NATIVE_DOUBLE, v.data());
  H5Sclose(s);
  H5Aclose(a);
  H5Fclose(f);
  return v;
}

void check_gadget_hdf5(const std::string& name, double redshift) {
  const std::string file = shared_data(name);
  SnapshotInfo info;
  const ParticleBatch b = read_snapshot({file}, {}, &info);
  ASSERT_EQ(info.count, 32768u);
  ASSERT_EQ(b.size(), 32768u);
  EXPECT_EQ(info.format, "gadget-hdf5");
  EXPECT_NE(info.hsml_convention.find("h = H/2"), std::string::npos);
  EXPECT_DOUBLE_EQ(info.box_size, 50000.0);
  EXPECT_NEAR(info.redshift, redshift, 1e-6);

  // Independent read: every value is a float32 in the file, so double(float) must match exactly.
  const std::vector<float> pos = h5_floats(file, "PartType0/Coordinates");
  const std::vector<float> hsml = h5_floats(file, "PartType0/SmoothingLength");
  const std::vector<float> rho = h5_floats(file, "PartType0/Density");
  ASSERT_EQ(pos.size(), 3 * b.size());
  for (std::size_t i :
       {std::size_t{0}, std::size_t{1}, std::size_t{2}, std::size_t{12345}, b.size() - 1}) {
    EXPECT_EQ(b.x[i], double(pos[3 * i]));
    EXPECT_EQ(b.y[i], double(pos[3 * i + 1]));
    EXPECT_EQ(b.z[i], double(pos[3 * i + 2]));
    EXPECT_EQ(b.h[i], 0.5 * double(hsml[i]));
    EXPECT_EQ(b.density[i], double(rho[i]));
  }
  // No Masses dataset: every gas particle has Header/MassTable[0] (README: 4.235).
  const double m0 = h5_attribute(file, "MassTable")[0];
  EXPECT_NEAR(m0, 4.235, 5e-4);  // README gives 4 significant digits
  for (const double m : b.mass) ASSERT_EQ(m, m0);

  // Positions inside the periodic box; h = H/2 with H >= the run's 420 kpc/h floor.
  const auto [xmin, xmax] = std::minmax_element(b.x.begin(), b.x.end());
  EXPECT_GE(*xmin, 0.0);
  EXPECT_LE(*xmax, 50000.0);
  const auto [hmin, hmax] = std::minmax_element(b.h.begin(), b.h.end());
  EXPECT_NEAR(*hmin, 210.0, 0.25);  // README: H from 420, quoted to the unit -> h to 0.25
  if (redshift == 0.0) {
    EXPECT_NEAR(*hmax, 3857.0, 0.25);  // README: H up to 7714 at z = 0
  }
  EXPECT_EQ(*hmin, 0.5 * double(*std::min_element(hsml.begin(), hsml.end())));
  EXPECT_EQ(*hmax, 0.5 * double(*std::max_element(hsml.begin(), hsml.end())));
}

TEST(RealData, Gadget2HdfZ0) { check_gadget_hdf5("gadget2-lcdm-gas-z0.hdf5", 0.0); }

TEST(RealData, Gadget2HdfZ2) {
  const std::string file = shared_data("gadget2-lcdm-gas-z2.hdf5");
  check_gadget_hdf5("gadget2-lcdm-gas-z2.hdf5", h5_attribute(file, "Redshift")[0]);
  EXPECT_NEAR(h5_attribute(file, "Redshift")[0], 2.0, 1e-3);
}

TEST(RealData, Gadget2HdfAllFields) {
  ReadOptions opt;
  opt.fields = {"*"};
  SnapshotInfo info;
  const ParticleBatch b = read_snapshot({shared_data("gadget2-lcdm-gas-z0.hdf5")}, opt, &info);
  for (const char* name :
       {"InternalEnergy", "ParticleIDs", "Velocities.x", "Velocities.y", "Velocities.z"}) {
    ASSERT_NE(b.column(name), nullptr) << name;
    EXPECT_EQ(b.column(name)->size(), b.size());
    EXPECT_NE(std::find(info.available_fields.begin(), info.available_fields.end(), name),
              info.available_fields.end());
  }
  const std::vector<float> vel =
      h5_floats(shared_data("gadget2-lcdm-gas-z0.hdf5"), "PartType0/Velocities");
  EXPECT_EQ(b.fields.at("Velocities.y")[7], double(vel[3 * 7 + 1]));
  EXPECT_EQ(b.column("SmoothingLength"), &b.h);
  EXPECT_EQ(b.column("Masses"), &b.mass);
  EXPECT_EQ(b.column("Density"), &b.density);
}

TEST(RealData, DarkMatterHasNoSmoothingLength) {
  ReadOptions opt;
  opt.particle_type = 1;
  const std::string file = shared_data("gadget2-lcdm-gas-z0.hdf5");
  const std::string msg = test::input_error_message([&] { open_snapshot({file}, opt); });
  EXPECT_NE(msg.find(file), std::string::npos) << msg;
  EXPECT_NE(msg.find("PartType1/SmoothingLength"), std::string::npos) << msg;
}

// Independent parse of the Phantom file: Fortran records HEAD POS VEL ID MASS U RHO HSML.
struct RawGadget {
  std::vector<unsigned char> bytes;
  std::vector<std::pair<std::size_t, std::size_t>> records;  // (data offset, length)
  explicit RawGadget(const std::string& path) : bytes(test::read_bytes(path)) {
    for (std::size_t off = 0; off + 4 <= bytes.size();) {
      std::uint32_t len;
      std::memcpy(&len, &bytes[off], 4);
      records.emplace_back(off + 4, len);
      off += len + 8;
    }
  }
  double f64(int record, std::size_t i) const {
    double v;
    std::memcpy(&v, &bytes[records[record].first + 8 * i], 8);
    return v;
  }
};

TEST(RealData, PhantomSedovGadgetFormat1) {
  const std::string file = shared_data("phantom-sedov-t0.1.gadget");
  ReadOptions opt;
  opt.fields = {"U"};
  SnapshotInfo info;
  const ParticleBatch b = read_snapshot({file}, opt, &info);
  ASSERT_EQ(info.count, 44928u);
  ASSERT_EQ(b.size(), 44928u);
  EXPECT_EQ(info.format, "gadget1");
  EXPECT_DOUBLE_EQ(info.time, 0.1);

  const RawGadget raw(file);
  ASSERT_EQ(raw.records.size(), 8u);                 // HEAD POS VEL ID MASS U RHO HSML
  ASSERT_EQ(raw.records[1].second, 44928u * 3 * 8);  // 8-byte floats
  for (std::size_t i : {std::size_t{0}, std::size_t{1}, std::size_t{20000}, b.size() - 1}) {
    EXPECT_EQ(b.x[i], raw.f64(1, 3 * i));
    EXPECT_EQ(b.y[i], raw.f64(1, 3 * i + 1));
    EXPECT_EQ(b.z[i], raw.f64(1, 3 * i + 2));
    EXPECT_EQ(b.mass[i], raw.f64(4, i));
    EXPECT_EQ(b.fields.at("U")[i], raw.f64(5, i));
    EXPECT_EQ(b.density[i], raw.f64(6, i));
    EXPECT_EQ(b.h[i], 0.5 * raw.f64(7, i));
  }
  // README: HSML 0.052-0.166 = 2h, so h 0.026-0.083; rho 0.068-2.13; all masses 2.2179e-5
  // (tolerances: half a unit in the README's last quoted digit).
  const auto [hmin, hmax] = std::minmax_element(b.h.begin(), b.h.end());
  EXPECT_NEAR(*hmin, 0.026, 0.0005);
  EXPECT_NEAR(*hmax, 0.083, 0.0005);
  const auto [rmin, rmax] = std::minmax_element(b.density.begin(), b.density.end());
  EXPECT_NEAR(*rmin, 0.068, 0.0005);
  EXPECT_NEAR(*rmax, 2.13, 0.005);
  for (const double m : b.mass) ASSERT_NEAR(m, 2.2179e-5, 0.00005e-5);
  // U down to ~1e-110: would underflow float32, so must come through as double.
  const auto& u = b.fields.at("U");
  const double umin = *std::min_element(u.begin(), u.end());
  EXPECT_GT(umin, 0.0);
  EXPECT_LT(umin, 1e-100);
  const auto [xmin, xmax] = std::minmax_element(b.x.begin(), b.x.end());
  EXPECT_GE(*xmin, -0.5);
  EXPECT_LE(*xmax, 0.5);
}

}  // namespace
}  // namespace sphstream::formats
