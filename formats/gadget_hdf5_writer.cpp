// GADGET HDF5 snapshot writer (SnapFormat 3 layout, gas as PartType0), streaming: each file's
// datasets are created at their final size when the stream reaches the file, each append()
// writes its hyperslab, and only one file is open at a time. See snapshot_writer.h for the
// conventions (SmoothingLength = 2h, Coordinates always float64, 1-based IDs).
#include <hdf5.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "formats/hdf5_util.h"
#include "formats/multi_file_writer.h"

namespace sphstream::formats {
namespace {

using hdf5::Hid;

void check(herr_t rc, const std::string& what) {
  if (rc < 0) throw std::runtime_error("HDF5: cannot " + what);
}

template <class T>
void write_attribute(hid_t group, const char* name, hid_t type, const T* values, hsize_t n) {
  Hid space = n == 1 ? Hid(H5Screate(H5S_SCALAR), H5Sclose, "create dataspace")
                     : Hid(H5Screate_simple(1, &n, nullptr), H5Sclose, "create dataspace");
  Hid attr(H5Acreate2(group, name, type, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
           std::string("create attribute ") + name);
  check(H5Awrite(attr.get(), type, values), std::string("write attribute ") + name);
}

// One dataset of PartType0 and where its values come from.
struct Column {
  enum class Source { Coordinates, Velocities, ParticleIDs, Masses, Density, Hsml, Field };
  std::string name;  // dataset name
  Source source;
  std::string field;  // ParticleBatch::fields name (scalar) or base name (vector)
  int components = 1;
  hid_t file_type;
  Hid dataset;  // of the file being written
};

class GadgetHdf5Writer final : public MultiFileWriter {
 public:
  GadgetHdf5Writer(const std::string& path, const SnapshotWriteOptions& options)
      : MultiFileWriter(path, options) {
    const hid_t real = options.double_precision ? H5T_IEEE_F64LE : H5T_IEEE_F32LE;
    const bool wide_ids = options.total_count >= (std::uint64_t{1} << 32);
    using S = Column::Source;
    add(Column{"Coordinates", S::Coordinates, "", 3, H5T_IEEE_F64LE, {}});
    const bool has_vel = std::count(options.fields.begin(), options.fields.end(), "Velocities");
    add(Column{"Velocities", S::Velocities, has_vel ? "Velocities" : "", 3, real, {}});
    add(Column{"ParticleIDs", S::ParticleIDs, "", 1, wide_ids ? H5T_STD_U64LE : H5T_STD_U32LE, {}});
    add(Column{"Masses", S::Masses, "", 1, real, {}});
    if (options.has_density) add(Column{"Density", S::Density, "", 1, real, {}});
    add(Column{"SmoothingLength", S::Hsml, "", 1, real, {}});
    for (const auto& f : options.fields) {
      // The standard datasets come from the batch's own columns (IDs are regenerated).
      if (f == "Velocities" || f == "Coordinates" || f == "ParticleIDs" || f == "Masses" ||
          f == "Density" || f == "SmoothingLength")
        continue;
      // Scalar or vector (base name of Name.x/.y/.z): known from the first batch.
      add(Column{f, S::Field, f, 0, real, {}});
    }
  }

 private:
  void check_batch(const ParticleBatch& batch) override {
    check_batch_columns(batch, paths()[0], options().has_density, options().fields);
    resolve_field_components(batch);
  }

  void write_slice(const ParticleBatch& batch, std::size_t first, std::size_t n) override {
    for (auto& c : columns_) write_column(c, batch, first, n);
  }

  void add(Column c) { columns_.push_back(std::move(c)); }

  void begin_file(int i) override {
    if (file_count() > static_cast<std::uint64_t>(std::numeric_limits<std::int32_t>::max()))
      throw std::invalid_argument(paths()[i] +
                                  ": more than 2^31-1 particles in one file; use "
                                  "more files");
    const std::string& tmp = current_temp();
    hid_t fid = -1;
    H5E_BEGIN_TRY {  // the HDF5 error stack would be printed; the exception says it in one line
      fid = H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    }
    H5E_END_TRY;
    file_id_ = Hid(fid, H5Fclose, "create " + tmp);
    write_header();
    Hid group(H5Gcreate2(file_id_.get(), "PartType0", H5P_DEFAULT, untimed(H5P_GROUP_CREATE).get(),
                         H5P_DEFAULT),
              H5Gclose, "create PartType0 in " + tmp);
    const Hid dcpl = untimed(H5P_DATASET_CREATE);
    for (auto& c : columns_) {
      const int comps = c.components;
      const std::array<hsize_t, 2> dims{file_count(), static_cast<hsize_t>(comps)};
      Hid space(H5Screate_simple(comps == 1 ? 1 : 2, dims.data(), nullptr), H5Sclose,
                "create dataspace");
      c.dataset = Hid(H5Dcreate2(group.get(), c.name.c_str(), c.file_type, space.get(), H5P_DEFAULT,
                                 dcpl.get(), H5P_DEFAULT),
                      H5Dclose, "create PartType0/" + c.name + " in " + tmp);
    }
  }

  // A listed field is scalar when the batch has it by name, else a vector of Name.x/.y/.z; the
  // first non-empty batch decides and later ones must agree.
  void resolve_field_components(const ParticleBatch& b) {
    if (b.size() == 0) return;
    for (auto& c : columns_) {
      if (c.source != Column::Source::Field) continue;
      const int comps = b.fields.count(c.field) ? 1 : 3;
      if (c.components == 0) c.components = comps;
      if (c.components != comps)
        throw std::invalid_argument(paths()[0] + ": field " + c.field +
                                    " changed between scalar and vector across batches");
    }
  }

  // Creation properties without the objects' modification times, which HDF5 records by default:
  // the same particles then give the same bytes (reproducible outputs, comparable by checksum).
  static Hid untimed(hid_t property_class) {
    Hid p(H5Pcreate(property_class), H5Pclose, "create a property list");
    H5Pset_obj_track_times(p.get(), false);
    return p;
  }

  void write_header() {
    Hid h(H5Gcreate2(file_id_.get(), "Header", H5P_DEFAULT, untimed(H5P_GROUP_CREATE).get(),
                     H5P_DEFAULT),
          H5Gclose, "create Header");
    const SnapshotWriteOptions& o = options();
    const std::uint64_t total = o.total_count;
    const std::array<std::int32_t, 6> this_file{static_cast<std::int32_t>(file_count())};
    const std::array<std::uint32_t, 6> low{static_cast<std::uint32_t>(total & 0xffffffffu)};
    const std::array<std::uint32_t, 6> high{static_cast<std::uint32_t>(total >> 32)};
    const std::array<double, 6> mass_table{};
    const std::array<std::uint32_t, 6> entropy_ics{};
    const std::int32_t nfiles = o.files, zero = 0, dp = o.double_precision;
    const double hubble = 1.0, omega = 0.0;
    write_attribute(h.get(), "NumPart_ThisFile", H5T_NATIVE_INT32, this_file.data(), 6);
    write_attribute(h.get(), "NumPart_Total", H5T_NATIVE_UINT32, low.data(), 6);
    write_attribute(h.get(), "NumPart_Total_HighWord", H5T_NATIVE_UINT32, high.data(), 6);
    write_attribute(h.get(), "MassTable", H5T_NATIVE_DOUBLE, mass_table.data(), 6);
    write_attribute(h.get(), "Time", H5T_NATIVE_DOUBLE, &o.time, 1);
    write_attribute(h.get(), "Redshift", H5T_NATIVE_DOUBLE, &o.redshift, 1);
    write_attribute(h.get(), "BoxSize", H5T_NATIVE_DOUBLE, &o.box_size, 1);
    write_attribute(h.get(), "NumFilesPerSnapshot", H5T_NATIVE_INT32, &nfiles, 1);
    write_attribute(h.get(), "Omega0", H5T_NATIVE_DOUBLE, &omega, 1);
    write_attribute(h.get(), "OmegaLambda", H5T_NATIVE_DOUBLE, &omega, 1);
    write_attribute(h.get(), "HubbleParam", H5T_NATIVE_DOUBLE, &hubble, 1);
    for (const char* flag :
         {"Flag_Sfr", "Flag_Cooling", "Flag_StellarAge", "Flag_Metals", "Flag_Feedback"})
      write_attribute(h.get(), flag, H5T_NATIVE_INT32, &zero, 1);
    write_attribute(h.get(), "Flag_Entropy_ICs", H5T_NATIVE_UINT32, entropy_ics.data(), 6);
    write_attribute(h.get(), "Flag_DoublePrecision", H5T_NATIVE_INT32, &dp, 1);
  }

  // Particles [first, first + n) of `batch` into rows [in_file(), in_file() + n) of column c.
  void write_column(Column& c, const ParticleBatch& b, std::size_t first, std::size_t n) {
    using S = Column::Source;
    const int comps = c.components;
    const std::vector<double>* src[3] = {nullptr, nullptr, nullptr};
    const std::string& file = current_temp();
    if (c.source == S::ParticleIDs) {
      std::vector<std::uint64_t> ids(n);
      for (std::size_t i = 0; i < n; ++i) ids[i] = written() + i + 1;
      write_rows(c, H5T_NATIVE_UINT64, ids.data(), n, file);
      return;
    }
    std::vector<double> buf(n * static_cast<std::size_t>(comps), 0.0);
    double scale = 1.0;
    switch (c.source) {
      case S::Coordinates:
        src[0] = &b.x, src[1] = &b.y, src[2] = &b.z;
        break;
      case S::Masses:
        src[0] = &b.mass;
        break;
      case S::Density:
        src[0] = &b.density;
        break;
      case S::Hsml:
        src[0] = &b.h, scale = 2.0;
        break;  // GADGET support radius H = 2h
      case S::Velocities:
      case S::Field:
        if (c.field.empty()) break;  // Velocities without data: zeros
        if (comps == 1) {
          src[0] = &b.fields.at(c.field);
        } else {
          src[0] = &b.fields.at(c.field + ".x");
          src[1] = &b.fields.at(c.field + ".y");
          src[2] = &b.fields.at(c.field + ".z");
        }
        break;
      case S::ParticleIDs:
        break;
    }
    for (int k = 0; k < comps; ++k) {
      if (src[k] == nullptr) continue;
      const double* s = src[k]->data() + first;
      for (std::size_t i = 0; i < n; ++i) buf[i * comps + k] = scale * s[i];
    }
    write_rows(c, H5T_NATIVE_DOUBLE, buf.data(), n, file);
  }

  void write_rows(Column& c, hid_t mem_type, const void* data, std::size_t n,
                  const std::string& file) {
    const std::array<hsize_t, 2> start{in_file(), 0};
    const std::array<hsize_t, 2> count{n, static_cast<hsize_t>(c.components)};
    const int rank = c.components == 1 ? 1 : 2;
    Hid mem(H5Screate_simple(rank, count.data(), nullptr), H5Sclose, "create dataspace");
    Hid space(H5Dget_space(c.dataset.get()), H5Sclose, "get dataspace");
    check(H5Sselect_hyperslab(space.get(), H5S_SELECT_SET, start.data(), nullptr, count.data(),
                              nullptr),
          "select rows");
    check(H5Dwrite(c.dataset.get(), mem_type, mem.get(), space.get(), H5P_DEFAULT, data),
          "write PartType0/" + c.name + " in " + file);
  }

  void end_file() override {
    const std::string& tmp = current_temp();
    for (auto& c : columns_) c.dataset.close_checked("PartType0/" + c.name + " in " + tmp);
    file_id_.close_checked(tmp);
  }

 private:
  // Destruction order matters: datasets, then the file, then (in MultiFileWriter) the
  // AtomicFiles, which remove uncommitted temporaries.
  Hid file_id_;
  std::vector<Column> columns_;
};

}  // namespace

std::unique_ptr<SnapshotWriter> open_gadget_hdf5_writer(const std::string& path,
                                                        const SnapshotWriteOptions& options) {
  return std::make_unique<GadgetHdf5Writer>(path, options);
}

}  // namespace sphstream::formats
