// Test helpers for the snapshot readers: a temporary directory, and writers of small HDF5 and
// GADGET binary files made with the HDF5 C API / raw bytes, independent of the library's own code,
// so tests can build exactly the layout (and the defects) they need.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#if __has_include(<hdf5.h>)
#include <hdf5.h>
#else
#include <hdf5/serial/hdf5.h>
#endif

#include "formats/snapshot_reader.h"

namespace sphstream::formats::test {

// A fresh directory under the system temp dir, removed with everything in it on destruction.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

 private:
  std::filesystem::path dir_;
};

// The real snapshots of tests/data, copies of the project's shared/data (SPHSTREAM_SHARED_DATA).
std::string shared_data(const std::string& name);

// A synthetic gas set whose particle g (global index) has these values, exact in float32 for
// g < 2^14 (used by the fixture files of several tests).
struct Synth {
  static double x(double g) { return 0.25 + g; }
  static double y(double g) { return 2.0 * g - 3.0; }
  static double z(double g) { return -0.5 * g; }
  static double support(double g) { return 0.125 + 0.0625 * g; }  // GADGET H = 2h
  static double rho(double g) { return 1.0 + g; }
  static double mass(double g) { return 0.5 + 0.25 * g; }
  static double u(double g) { return 0.75 * (g + 1.0); }
};

// ---- HDF5 --------------------------------------------------------------------------------------

struct H5Attr {
  std::string object;  // group, created if absent: "Header", "HydroScheme"
  std::string name;
  hid_t file_type;  // e.g. H5T_STD_U32LE, H5T_IEEE_F64LE
  std::vector<double> values;
};

struct H5Data {
  std::string path;    // "PartType0/Coordinates"; the group is created if absent
  hid_t file_type;     // element type on disk; values are converted by HDF5
  int components = 1;  // 1: shape (N); 3: shape (N, 3), values row-major
  std::vector<double> values;
  std::size_t chunk_rows = 0;  // > 0: chunked, this many rows a chunk, deflated
};

struct H5Fixture {
  std::vector<H5Attr> attributes;
  std::vector<H5Data> datasets;
  std::vector<std::string> groups;  // extra (empty) groups, e.g. "Constants"
};

// GADGET-2 style Header attributes (NumPart_* as u32, the rest as f64).
std::vector<H5Attr> gadget_header(const std::array<double, 6>& this_file,
                                  const std::array<double, 6>& total,
                                  const std::array<double, 6>& mass_table, int num_files,
                                  double box_size = 0.0);

void write_h5(const std::string& path, const H5Fixture& f);

// GADGET-HDF5 gas datasets (Coordinates, SmoothingLength = Synth::support, Density, Masses,
// InternalEnergy, Velocities = (g, -g, 2g)) for the particles g = first .. first + n - 1, stored
// with element type `float_type`.
std::vector<H5Data> synth_gas_datasets(std::size_t first, std::size_t n, hid_t float_type);

// ---- GADGET binary ------------------------------------------------------------------------------

struct GadgetBlock {
  std::string label;  // format-2 label (padded to 4 chars); ignored for format 1
  int elem_size = 8;  // 4 or 8
  bool integer = false;
  std::vector<double>
      values;  // in file order (rows of all types it covers, components interleaved)
};

struct GadgetFixture {
  int format = 1;
  bool big_endian = false;
  std::array<std::uint32_t, 6> npart{}, npart_total{}, high_word{};
  std::array<double, 6> massarr{};
  double time = 0, redshift = 0, box_size = 0;
  std::int32_t num_files = 1;
  std::vector<GadgetBlock> blocks;
};

std::vector<unsigned char> gadget_bytes(const GadgetFixture& g);
void write_bytes(const std::string& path, const std::vector<unsigned char>& bytes);
std::vector<unsigned char> read_bytes(const std::string& path);

// map()'s columns against read() of the whole snapshot, value for value (gtest failures), and
// `parts` mapped parts.
void expect_mapped_as_read(SnapshotReader& reader, std::size_t parts);

// The message of the formats::InputError `f` throws; an empty string (and a test failure) if it
// throws none.
std::string input_error_message(const std::function<void()>& f);

}  // namespace sphstream::formats::test
