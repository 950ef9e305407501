// Implementation of the test helpers in snapshot_fixture.h.
#include "formats/snapshot_fixture.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <bit>
#include <cstring>
#include <fstream>
#include <optional>
#include <random>
#include <stdexcept>

#include "formats/input_error.h"
#include "formats/particle_columns.h"

namespace sphstream::formats::test {

TempDir::TempDir() {
  static std::atomic<int> serial{0};
  std::random_device rd;
  dir_ = std::filesystem::temp_directory_path() /
         ("sphstream-formats-" + std::to_string(::getpid()) + "-" + std::to_string(serial++) + "-" +
          std::to_string(rd()));
  std::filesystem::create_directories(dir_);
}

TempDir::~TempDir() {
  std::error_code ec;
  std::filesystem::remove_all(dir_, ec);
}

std::string shared_data(const std::string& name) {
  return (std::filesystem::path(SPHSTREAM_SHARED_DATA) / name).string();
}

namespace {

void check(herr_t rc, const std::string& what) {
  if (rc < 0) throw std::runtime_error("HDF5 fixture: " + what);
}

// Opens group `path` (relative), creating it and its parents as needed; caller closes.
hid_t ensure_group(hid_t file, const std::string& path) {
  std::size_t pos = 0;
  while (true) {
    pos = path.find('/', pos);
    const std::string prefix = path.substr(0, pos);
    if (H5Lexists(file, prefix.c_str(), H5P_DEFAULT) <= 0) {
      const hid_t g = H5Gcreate2(file, prefix.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
      if (g < 0) throw std::runtime_error("HDF5 fixture: cannot create group " + prefix);
      H5Gclose(g);
    }
    if (pos == std::string::npos) break;
    ++pos;
  }
  return H5Gopen2(file, path.c_str(), H5P_DEFAULT);
}

}  // namespace

std::vector<H5Attr> gadget_header(const std::array<double, 6>& this_file,
                                  const std::array<double, 6>& total,
                                  const std::array<double, 6>& mass_table, int num_files,
                                  double box_size) {
  auto v = [](const std::array<double, 6>& a) { return std::vector<double>(a.begin(), a.end()); };
  return {{"Header", "NumPart_ThisFile", H5T_STD_I32LE, v(this_file)},
          {"Header", "NumPart_Total", H5T_STD_U32LE, v(total)},
          {"Header", "NumPart_Total_HighWord", H5T_STD_U32LE, std::vector<double>(6, 0.0)},
          {"Header", "MassTable", H5T_IEEE_F64LE, v(mass_table)},
          {"Header", "NumFilesPerSnapshot", H5T_STD_I32LE, {double(num_files)}},
          {"Header", "BoxSize", H5T_IEEE_F64LE, {box_size}},
          {"Header", "Time", H5T_IEEE_F64LE, {1.0}},
          {"Header", "Redshift", H5T_IEEE_F64LE, {0.0}}};
}

void write_h5(const std::string& path, const H5Fixture& f) {
  const hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (file < 0) throw std::runtime_error("HDF5 fixture: cannot create " + path);
  for (const std::string& g : f.groups) H5Gclose(ensure_group(file, g));
  for (const H5Attr& a : f.attributes) {
    const hid_t g = ensure_group(file, a.object);
    const hsize_t n = a.values.size();
    const hid_t space = n == 1 ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &n, nullptr);
    const hid_t attr = H5Acreate2(g, a.name.c_str(), a.file_type, space, H5P_DEFAULT, H5P_DEFAULT);
    check(H5Awrite(attr, H5T_NATIVE_DOUBLE, a.values.data()), "attribute " + a.name);
    H5Aclose(attr);
    H5Sclose(space);
    H5Gclose(g);
  }
  for (const H5Data& d : f.datasets) {
    const auto slash = d.path.rfind('/');
    const hid_t g = ensure_group(file, d.path.substr(0, slash));
    const hsize_t dims[2] = {d.values.size() / static_cast<hsize_t>(d.components),
                             static_cast<hsize_t>(d.components)};
    const hid_t space = H5Screate_simple(d.components == 1 ? 1 : 2, dims, nullptr);
    const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    if (d.chunk_rows > 0) {
      const hsize_t chunk[2] = {d.chunk_rows, dims[1]};
      H5Pset_chunk(dcpl, d.components == 1 ? 1 : 2, chunk);
      H5Pset_deflate(dcpl, 1);
    }
    const hid_t set = H5Dcreate2(g, d.path.substr(slash + 1).c_str(), d.file_type, space,
                                 H5P_DEFAULT, dcpl, H5P_DEFAULT);
    H5Pclose(dcpl);
    if (!d.values.empty())
      check(H5Dwrite(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, d.values.data()),
            "dataset " + d.path);
    H5Dclose(set);
    H5Sclose(space);
    H5Gclose(g);
  }
  H5Fclose(file);
}

std::vector<H5Data> synth_gas_datasets(std::size_t first, std::size_t n, hid_t float_type) {
  std::vector<double> pos, vel, hsml, rho, mass, u;
  for (std::size_t i = 0; i < n; ++i) {
    const double g = static_cast<double>(first + i);
    pos.insert(pos.end(), {Synth::x(g), Synth::y(g), Synth::z(g)});
    vel.insert(vel.end(), {g, -g, 2.0 * g});
    hsml.push_back(Synth::support(g));
    rho.push_back(Synth::rho(g));
    mass.push_back(Synth::mass(g));
    u.push_back(Synth::u(g));
  }
  return {{"PartType0/Coordinates", float_type, 3, pos},
          {"PartType0/Velocities", float_type, 3, vel},
          {"PartType0/SmoothingLength", float_type, 1, hsml},
          {"PartType0/Density", float_type, 1, rho},
          {"PartType0/Masses", float_type, 1, mass},
          {"PartType0/InternalEnergy", float_type, 1, u}};
}

namespace {

// Appends the bytes of an unsigned value in the requested byte order.
template <typename U>
void put(std::vector<unsigned char>& out, U v, bool big_endian) {
  unsigned char b[sizeof(U)];
  for (std::size_t i = 0; i < sizeof(U); ++i) {
    const std::size_t shift = 8 * (big_endian ? sizeof(U) - 1 - i : i);
    b[i] = static_cast<unsigned char>(v >> shift);
  }
  out.insert(out.end(), b, b + sizeof(U));
}

void put_record(std::vector<unsigned char>& out, const std::vector<unsigned char>& data,
                bool big_endian) {
  put<std::uint32_t>(out, static_cast<std::uint32_t>(data.size()), big_endian);
  out.insert(out.end(), data.begin(), data.end());
  put<std::uint32_t>(out, static_cast<std::uint32_t>(data.size()), big_endian);
}

void put_label(std::vector<unsigned char>& out, std::string label, std::size_t data_bytes,
               bool big_endian) {
  label.resize(4, ' ');
  std::vector<unsigned char> rec(label.begin(), label.end());
  put<std::uint32_t>(rec, static_cast<std::uint32_t>(data_bytes + 8), big_endian);
  put_record(out, rec, big_endian);
}

}  // namespace

std::vector<unsigned char> gadget_bytes(const GadgetFixture& g) {
  const bool be = g.big_endian;
  std::vector<unsigned char> header;
  for (int t = 0; t < 6; ++t) put<std::uint32_t>(header, g.npart[t], be);
  for (int t = 0; t < 6; ++t) put(header, std::bit_cast<std::uint64_t>(g.massarr[t]), be);
  put(header, std::bit_cast<std::uint64_t>(g.time), be);
  put(header, std::bit_cast<std::uint64_t>(g.redshift), be);
  put<std::uint32_t>(header, 0, be);  // flag_sfr
  put<std::uint32_t>(header, 0, be);  // flag_feedback
  for (int t = 0; t < 6; ++t) put<std::uint32_t>(header, g.npart_total[t], be);
  put<std::uint32_t>(header, 0, be);  // flag_cooling
  put<std::uint32_t>(header, static_cast<std::uint32_t>(g.num_files), be);
  put(header, std::bit_cast<std::uint64_t>(g.box_size), be);
  for (int i = 0; i < 3; ++i) put(header, std::bit_cast<std::uint64_t>(0.5), be);  // cosmology
  put<std::uint32_t>(header, 0, be);  // flag_stellarage
  put<std::uint32_t>(header, 0, be);  // flag_metals
  for (int t = 0; t < 6; ++t) put<std::uint32_t>(header, g.high_word[t], be);
  header.resize(256, 0);

  std::vector<unsigned char> out;
  if (g.format == 2) put_label(out, "HEAD", header.size(), be);
  put_record(out, header, be);
  for (const GadgetBlock& b : g.blocks) {
    std::vector<unsigned char> data;
    for (const double v : b.values) {
      if (b.integer && b.elem_size == 4)
        put<std::uint32_t>(data, static_cast<std::uint32_t>(v), be);
      else if (b.integer)
        put<std::uint64_t>(data, static_cast<std::uint64_t>(v), be);
      else if (b.elem_size == 4)
        put(data, std::bit_cast<std::uint32_t>(static_cast<float>(v)), be);
      else
        put(data, std::bit_cast<std::uint64_t>(v), be);
    }
    if (g.format == 2) put_label(out, b.label, data.size(), be);
    put_record(out, data, be);
  }
  return out;
}

void write_bytes(const std::string& path, const std::vector<unsigned char>& bytes) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  if (!f) throw std::runtime_error("cannot write " + path);
}

std::vector<unsigned char> read_bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::vector<unsigned char>(std::istreambuf_iterator<char>(f), {});
}

std::string input_error_message(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected InputError, got another exception: " << e.what();
    return "";
  }
  ADD_FAILURE() << "expected InputError, nothing was thrown";
  return "";
}

void expect_mapped_as_read(SnapshotReader& reader, std::size_t parts) {
  const ParticleBatch read = reader.read(0, reader.info().count);
  const std::optional<SnapshotReader::Mapped> mapped = reader.map();
  ASSERT_TRUE(mapped.has_value());
  ASSERT_EQ(mapped->parts.size(), parts);
  std::size_t at = 0;
  for (const ParticleColumns& c : mapped->parts)
    for (std::size_t i = 0; i < c.size(); ++i, ++at) {
      ASSERT_EQ(c.x[i], read.x[at]) << at;
      ASSERT_EQ(c.y[i], read.y[at]) << at;
      ASSERT_EQ(c.z[i], read.z[at]) << at;
      ASSERT_EQ(c.h[i], read.h[at]) << at;  // h = H/2 as read() converts it
      ASSERT_EQ(c.mass[i], read.mass[at]) << at;
    }
  EXPECT_EQ(at, read.size());
}

}  // namespace sphstream::formats::test
