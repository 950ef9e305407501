// The GADGET HDF5 and GADGET-1 writers, read back independently of the project's readers: HDF5
// through the HDF5 C API, GADGET-1 by parsing its bytes. Values must come back equal to the
// input rounded once to the stored precision; a failed write must leave no file behind.
#include <gtest/gtest.h>

#if __has_include(<hdf5.h>)
#include <hdf5.h>
#else
#include <hdf5/serial/hdf5.h>
#endif

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "formats/snapshot_writer.h"
#include "generate/plummer.h"

namespace sphstream::formats {
namespace {

namespace fs = std::filesystem;

class SnapshotWriterTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("sphstream_writer_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    gen::PlummerOptions o;
    o.n = 1000;
    o.seed = 9;
    o.center = {1e9, -1e9, 0.5};  // float32 would destroy these positions
    batch_ = gen::make_plummer(o);
    for (const char* c :
         {"Velocities.x", "Velocities.y", "Velocities.z", "Accel.x", "Accel.y", "Accel.z"}) {
      auto& v = batch_.fields[c];
      for (std::size_t i = 0; i < batch_.size(); ++i) v.push_back(0.001 * double(i) + c[0]);
    }
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  std::size_t files_in_dir() const {
    return static_cast<std::size_t>(std::distance(fs::directory_iterator(dir_), {}));
  }

  fs::path dir_;
  ParticleBatch batch_;
};

// ---- HDF5 read-back helpers (C API) ----

struct Dataset {
  std::vector<double> values;  // converted by HDF5 to double (exact from float32 and float64)
  std::vector<hsize_t> dims;
  std::size_t stored_size = 0;  // bytes per element in the file
};

Dataset read_dataset(hid_t file, const std::string& name) {
  Dataset d;
  const hid_t ds = H5Dopen2(file, name.c_str(), H5P_DEFAULT);
  EXPECT_GE(ds, 0) << name;
  const hid_t space = H5Dget_space(ds);
  d.dims.resize(H5Sget_simple_extent_ndims(space));
  H5Sget_simple_extent_dims(space, d.dims.data(), nullptr);
  std::size_t n = 1;
  for (hsize_t x : d.dims) n *= x;
  d.values.resize(n);
  const hid_t type = H5Dget_type(ds);
  d.stored_size = H5Tget_size(type);
  EXPECT_GE(H5Dread(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, d.values.data()), 0);
  H5Tclose(type);
  H5Sclose(space);
  H5Dclose(ds);
  return d;
}

std::vector<double> read_attribute(hid_t file, const char* name) {
  const hid_t g = H5Gopen2(file, "Header", H5P_DEFAULT);
  const hid_t a = H5Aopen(g, name, H5P_DEFAULT);
  EXPECT_GE(a, 0) << name;
  const hid_t space = H5Aget_space(a);
  const hssize_t n = H5Sget_simple_extent_npoints(space);
  std::vector<double> v(static_cast<std::size_t>(n));
  EXPECT_GE(H5Aread(a, H5T_NATIVE_DOUBLE, v.data()), 0);
  H5Sclose(space);
  H5Aclose(a);
  H5Gclose(g);
  return v;
}

// Expected stored value: the double rounded to float32 (or kept) and back.
double stored(double v, bool dp) { return dp ? v : double(static_cast<float>(v)); }

// Checks rows [first, first + n) of the batch against one file's PartType0.
void expect_hdf5_rows(const std::string& file, const ParticleBatch& b, std::size_t first,
                      std::size_t n, bool dp) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0) << file;
  const Dataset pos = read_dataset(f, "PartType0/Coordinates");
  ASSERT_EQ(pos.dims, (std::vector<hsize_t>{n, 3}));
  EXPECT_EQ(pos.stored_size, 8u);  // always float64
  const std::size_t real = dp ? 8 : 4;
  const Dataset hsml = read_dataset(f, "PartType0/SmoothingLength");
  const Dataset mass = read_dataset(f, "PartType0/Masses");
  const Dataset rho = read_dataset(f, "PartType0/Density");
  const Dataset u = read_dataset(f, "PartType0/InternalEnergy");
  const Dataset vel = read_dataset(f, "PartType0/Velocities");
  const Dataset acc = read_dataset(f, "PartType0/Accel");
  const Dataset ids = read_dataset(f, "PartType0/ParticleIDs");
  for (const Dataset* d : {&hsml, &mass, &rho, &u, &vel, &acc}) EXPECT_EQ(d->stored_size, real);
  ASSERT_EQ(acc.dims, (std::vector<hsize_t>{n, 3}));
  ASSERT_EQ(hsml.dims, (std::vector<hsize_t>{n}));
  for (std::size_t r = 0; r < n; ++r) {
    const std::size_t i = first + r;
    ASSERT_EQ(pos.values[3 * r], b.x[i]);
    ASSERT_EQ(pos.values[3 * r + 1], b.y[i]);
    ASSERT_EQ(pos.values[3 * r + 2], b.z[i]);
    ASSERT_EQ(hsml.values[r], stored(2.0 * b.h[i], dp));  // GADGET support radius 2h
    ASSERT_EQ(mass.values[r], stored(b.mass[i], dp));
    ASSERT_EQ(rho.values[r], stored(b.density[i], dp));
    ASSERT_EQ(u.values[r], stored(b.fields.at("InternalEnergy")[i], dp));
    ASSERT_EQ(vel.values[3 * r + 1], stored(b.fields.at("Velocities.y")[i], dp));
    ASSERT_EQ(acc.values[3 * r + 2], stored(b.fields.at("Accel.z")[i], dp));
    ASSERT_EQ(ids.values[r], double(i + 1));
  }
  H5Fclose(f);
}

TEST_F(SnapshotWriterTest, Hdf5SingleFileRoundTrip) {
  for (bool dp : {false, true}) {
    SnapshotWriteOptions o;
    o.double_precision = dp;
    o.time = 0.25;
    o.box_size = 0;
    const std::string p = path(dp ? "snap_d.hdf5" : "snap.hdf5");
    EXPECT_EQ(write_snapshot(p, batch_, o), std::vector<std::string>{p});
    expect_hdf5_rows(p, batch_, 0, batch_.size(), dp);
    const hid_t f = H5Fopen(p.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    EXPECT_EQ(read_attribute(f, "NumPart_ThisFile"), (std::vector<double>{1000, 0, 0, 0, 0, 0}));
    EXPECT_EQ(read_attribute(f, "NumPart_Total"), (std::vector<double>{1000, 0, 0, 0, 0, 0}));
    EXPECT_EQ(read_attribute(f, "NumPart_Total_HighWord"), std::vector<double>(6, 0.0));
    EXPECT_EQ(read_attribute(f, "MassTable"), std::vector<double>(6, 0.0));
    EXPECT_EQ(read_attribute(f, "NumFilesPerSnapshot"), std::vector<double>{1});
    EXPECT_EQ(read_attribute(f, "Time"), std::vector<double>{0.25});
    EXPECT_EQ(read_attribute(f, "Flag_DoublePrecision"), std::vector<double>{dp ? 1.0 : 0.0});
    H5Fclose(f);
  }
  EXPECT_EQ(files_in_dir(), 2u);  // no temporaries left
}

TEST_F(SnapshotWriterTest, Hdf5MultiFileStreamedInUnevenBatches) {
  SnapshotWriteOptions o;
  o.files = 3;
  o.total_count = batch_.size();
  o.fields = writable_fields(batch_);
  auto w = open_snapshot_writer(path("multi.hdf5"), o);
  // Batches of 137 particles cross the file boundaries (334, 333, 333).
  for (std::size_t first = 0; first < batch_.size(); first += 137) {
    ParticleBatch part;
    const std::size_t n = std::min<std::size_t>(137, batch_.size() - first);
    auto cut = [&](const std::vector<double>& v) {
      return std::vector<double>(v.begin() + first, v.begin() + first + n);
    };
    part.x = cut(batch_.x), part.y = cut(batch_.y), part.z = cut(batch_.z);
    part.h = cut(batch_.h), part.mass = cut(batch_.mass), part.density = cut(batch_.density);
    for (const auto& [name, v] : batch_.fields) part.fields[name] = cut(v);
    w->append(part);
  }
  EXPECT_EQ(files_in_dir(), 3u);  // temporaries only, not yet renamed
  EXPECT_FALSE(fs::exists(path("multi.0.hdf5")));
  w->close();
  const std::vector<std::string> expect{path("multi.0.hdf5"), path("multi.1.hdf5"),
                                        path("multi.2.hdf5")};
  ASSERT_EQ(w->paths(), expect);
  std::size_t first = 0;
  for (int i = 0; i < 3; ++i) {
    const std::size_t n = i == 0 ? 334 : 333;
    expect_hdf5_rows(expect[i], batch_, first, n, false);
    const hid_t f = H5Fopen(expect[i].c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    EXPECT_EQ(read_attribute(f, "NumPart_ThisFile")[0], double(n));
    EXPECT_EQ(read_attribute(f, "NumPart_Total")[0], 1000.0);
    EXPECT_EQ(read_attribute(f, "NumFilesPerSnapshot")[0], 3.0);
    H5Fclose(f);
    first += n;
  }
  EXPECT_EQ(files_in_dir(), 3u);
}

// ---- GADGET-1 read-back: parse the records ----

struct Record {
  std::vector<char> bytes;
};

std::vector<Record> parse_records(const std::string& file) {
  std::ifstream in(file, std::ios::binary);
  std::vector<char> all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<Record> out;
  std::size_t at = 0;
  while (at < all.size()) {
    std::int32_t head, tail;
    std::memcpy(&head, all.data() + at, 4);
    EXPECT_LE(at + 8 + std::size_t(head), all.size());
    std::memcpy(&tail, all.data() + at + 4 + head, 4);
    EXPECT_EQ(head, tail) << "record marker mismatch at byte " << at;
    out.push_back({std::vector<char>(all.begin() + at + 4, all.begin() + at + 4 + head)});
    at += 8 + std::size_t(head);
  }
  return out;
}

template <class T>
T get(const std::vector<char>& v, std::size_t byte) {
  T x;
  std::memcpy(&x, v.data() + byte, sizeof(T));
  return x;
}

double real_at(const Record& r, std::size_t i, bool dp) {
  return dp ? get<double>(r.bytes, 8 * i) : double(get<float>(r.bytes, 4 * i));
}

TEST_F(SnapshotWriterTest, Gadget1RoundTripFloat32AndFloat64) {
  for (bool dp : {false, true}) {
    SnapshotWriteOptions o;
    o.format = SnapshotFormat::Gadget1;
    o.double_precision = dp;
    o.time = 0.5;
    o.box_size = 3.0;
    const std::string p = path(dp ? "snap_d.gadget" : "snap.gadget");
    write_snapshot(p, batch_, o);
    const std::vector<Record> rec = parse_records(p);
    ASSERT_EQ(rec.size(), 8u);  // header POS VEL ID MASS U RHO HSML
    const auto& h = rec[0].bytes;
    ASSERT_EQ(h.size(), 256u);
    EXPECT_EQ(get<std::int32_t>(h, 0), 1000);                                // npart[0]
    for (int t = 0; t < 6; ++t) EXPECT_EQ(get<double>(h, 24 + 8 * t), 0.0);  // massarr
    EXPECT_EQ(get<double>(h, 72), 0.5);                                      // time
    EXPECT_EQ(get<std::uint32_t>(h, 96), 1000u);                             // npartTotal[0]
    EXPECT_EQ(get<std::int32_t>(h, 124), 1);                                 // num_files
    EXPECT_EQ(get<double>(h, 128), 3.0);                                     // BoxSize
    const std::size_t n = batch_.size(), real = dp ? 8 : 4;
    const std::size_t sizes[] = {3 * n * real, 3 * n * real, 4 * n,   n * real,
                                 n * real,     n * real,     n * real};
    for (int blk = 0; blk < 7; ++blk) ASSERT_EQ(rec[blk + 1].bytes.size(), sizes[blk]);
    const auto& u = batch_.fields.at("InternalEnergy");
    for (std::size_t i = 0; i < n; ++i) {
      ASSERT_EQ(real_at(rec[1], 3 * i, dp), stored(batch_.x[i], dp));
      ASSERT_EQ(real_at(rec[1], 3 * i + 2, dp), stored(batch_.z[i], dp));
      ASSERT_EQ(real_at(rec[2], 3 * i, dp), stored(batch_.fields.at("Velocities.x")[i], dp));
      ASSERT_EQ(get<std::uint32_t>(rec[3].bytes, 4 * i), i + 1);
      ASSERT_EQ(real_at(rec[4], i, dp), stored(batch_.mass[i], dp));
      ASSERT_EQ(real_at(rec[5], i, dp), stored(u[i], dp));
      ASSERT_EQ(real_at(rec[6], i, dp), stored(batch_.density[i], dp));
      ASSERT_EQ(real_at(rec[7], i, dp), stored(2.0 * batch_.h[i], dp));  // HSML = 2h
    }
  }
}

TEST_F(SnapshotWriterTest, Gadget1MultiFile) {
  SnapshotWriteOptions o;
  o.format = SnapshotFormat::Gadget1;
  o.files = 2;
  const auto paths = write_snapshot(path("snap"), batch_, o);
  ASSERT_EQ(paths, (std::vector<std::string>{path("snap.0"), path("snap.1")}));
  for (int f = 0; f < 2; ++f) {
    const auto rec = parse_records(paths[f]);
    ASSERT_EQ(rec.size(), 8u);
    EXPECT_EQ(get<std::int32_t>(rec[0].bytes, 0), 500);
    EXPECT_EQ(get<std::uint32_t>(rec[0].bytes, 96), 1000u);
    EXPECT_EQ(get<std::int32_t>(rec[0].bytes, 124), 2);
    for (std::size_t i = 0; i < 500; ++i) {
      ASSERT_EQ(get<std::uint32_t>(rec[3].bytes, 4 * i), 500 * f + i + 1);
      ASSERT_EQ(real_at(rec[7], i, false), stored(2.0 * batch_.h[500 * f + i], false));
    }
  }
}

TEST_F(SnapshotWriterTest, FailedWriteLeavesNothing) {
  for (SnapshotFormat format : {SnapshotFormat::GadgetHdf5, SnapshotFormat::Gadget1}) {
    SnapshotWriteOptions o;
    o.format = format;
    o.files = 2;
    o.total_count = batch_.size();
    o.fields = writable_fields(batch_);
    {
      // Abandoned half-way (as when the generator throws): destroyed without close().
      auto w = open_snapshot_writer(path("a.hdf5"), o);
      ParticleBatch first = batch_;
      for (auto* v : {&first.x, &first.y, &first.z, &first.h, &first.mass, &first.density})
        v->resize(700);
      for (auto& [name, v] : first.fields) v.resize(700);
      w->append(first);  // fills file 0, starts file 1
      EXPECT_EQ(files_in_dir(), 2u);
    }
    EXPECT_EQ(files_in_dir(), 0u);
    {
      // close() before all promised particles arrived throws and leaves nothing.
      auto w = open_snapshot_writer(path("b.hdf5"), o);
      EXPECT_THROW(w->close(), std::invalid_argument);
    }
    EXPECT_EQ(files_in_dir(), 0u);
    {
      // A batch missing a promised column is rejected.
      auto w = open_snapshot_writer(path("c.hdf5"), o);
      ParticleBatch bad = batch_;
      bad.density.clear();
      EXPECT_THROW(w->append(bad), std::invalid_argument);
      bad = batch_;
      bad.x.push_back(0.0);  // more x than y
      EXPECT_THROW(w->append(bad), std::invalid_argument);
    }
    EXPECT_EQ(files_in_dir(), 0u);
  }
  // GADGET-1 cannot store a batch without density.
  SnapshotWriteOptions g;
  g.format = SnapshotFormat::Gadget1;
  g.total_count = 10;
  g.has_density = false;
  EXPECT_THROW(open_snapshot_writer(path("d"), g), std::invalid_argument);
}

TEST(SnapshotWriterNames, FilePathsAndFormats) {
  EXPECT_EQ(snapshot_file_paths("a/snap.hdf5", 2),
            (std::vector<std::string>{"a/snap.0.hdf5", "a/snap.1.hdf5"}));
  EXPECT_EQ(snapshot_file_paths("x.h5", 1), std::vector<std::string>{"x.h5"});
  EXPECT_EQ(snapshot_file_paths("snap_010", 2),
            (std::vector<std::string>{"snap_010.0", "snap_010.1"}));
  EXPECT_EQ(snapshot_format_from_path("a.h5"), SnapshotFormat::GadgetHdf5);
  EXPECT_EQ(snapshot_format_from_path("a.gadget"), SnapshotFormat::Gadget1);
  EXPECT_EQ(snapshot_file_count(10, 3, 0), 4u);
  EXPECT_EQ(snapshot_file_count(10, 3, 2), 3u);
}

}  // namespace
}  // namespace sphstream::formats
