// HDF5 snapshot reader (GADGET / SWIFT / EAGLE layout), see hdf5_reader.h. One open() checks the
// headers of all parts and the datasets of every part holding particles of the selected type;
// read(first, n) then reads each part's rows by hyperslab in the file's precision (HDF5's own
// conversion to double is a serial pass), converts and de-interleaves them into the batch's
// double columns on threads, and validates them.
#include "formats/hdf5_reader.h"

#include <fmt/format.h>
#include <hdf5.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>

#include "formats/file_mapping.h"
#include "formats/hdf5_util.h"
#include "formats/huge_pages.h"
#include "formats/input_error.h"
#include "formats/validate.h"

namespace sphstream::formats {

namespace {

using hdf5::attribute;
using hdf5::CrashGuard;
using hdf5::exists;
using hdf5::group_members;
using hdf5::Hid;
using hdf5::open_file;
using hdf5::per_particle_shape;
using hdf5::QuietErrors;
using hdf5::Shape;

// SWIFT's kernel_gamma (support / h) of the cubic spline, used when /HydroScheme lacks it.
constexpr double kCubicSplineGamma = 1.825742;

// The Header attributes a reader needs from each part.
struct Header {
  std::vector<double> this_file, total, high_word, mass_table;
  double num_files = 1, box_size = 0, time = 0, redshift = 0;
};

Header read_header(hid_t file, const std::string& path) {
  Header h;
  auto this_file = attribute(file, "Header", "NumPart_ThisFile");
  if (!this_file) throw InputError(path, "Header/NumPart_ThisFile", -1, "missing");
  h.this_file = *this_file;
  h.total = attribute(file, "Header", "NumPart_Total").value_or(std::vector<double>{});
  h.high_word = attribute(file, "Header", "NumPart_Total_HighWord").value_or(std::vector<double>{});
  h.mass_table = attribute(file, "Header", "MassTable").value_or(std::vector<double>{});
  h.num_files = attribute(file, "Header", "NumFilesPerSnapshot").value_or(std::vector{1.0})[0];
  h.box_size = attribute(file, "Header", "BoxSize").value_or(std::vector{0.0})[0];
  h.time = attribute(file, "Header", "Time").value_or(std::vector{0.0})[0];
  h.redshift = attribute(file, "Header", "Redshift").value_or(std::vector{0.0})[0];
  return h;
}

double at_or_zero(const std::vector<double>& v, std::size_t i) { return i < v.size() ? v[i] : 0.0; }

// A header count (read as double) as an integer: a negative, fractional, huge or NaN one is
// refused (converting it to uint64 was undefined behaviour, found by the HDF5 fuzz target).
std::uint64_t count_at(const std::vector<double>& v, std::size_t i, const std::string& file,
                       const std::string& label) {
  const double c = at_or_zero(v, i);
  if (!(c >= 0.0 && c < 9007199254740992.0 && c == std::floor(c)))  // [0, 2^53), whole
    throw InputError(file, fmt::format("{}[{}]", label, i), -1,
                     fmt::format("is {}, not a particle count", c));
  return static_cast<std::uint64_t>(c);
}

// How the core columns are stored, decided from the first part holding particles of the type.
struct Layout {
  std::string format = "gadget-hdf5";
  std::string group;                // "PartType<N>"
  std::string hsml, density, mass;  // dataset names in the group; density / mass empty if absent
  double h_factor = 0.5;            // our h = h_factor * stored value
  std::string convention;
};

// An extra per-particle dataset to read, and which batch field each component goes to.
struct FieldRead {
  std::string dataset;
  Shape shape;
  std::array<std::string, 3> targets;  // batch field per component; empty: not wanted
};

const char* const kAxes[3] = {"x", "y", "z"};

struct Part {
  std::string path;
  std::uint64_t count = 0;  // NumPart_ThisFile[type]
  double mass_table = 0.0;  // Header/MassTable[type]
};

class Hdf5Reader final : public SnapshotReader {
 public:
  Hdf5Reader(const std::vector<std::string>& paths, const ReadOptions& options);
  const SnapshotInfo& info() const override { return info_; }
  ParticleBatch read(std::uint64_t first, std::uint64_t n) override;
  std::optional<Mapped> map() override;

 private:
  // Rows [0, count) of `dataset` in part `part`, `components` values a row, as mapped columns
  // (one per component) times `scale`, or nullopt where the file does not store them so.
  struct MappedDataset {
    std::shared_ptr<const FileMapping> mapping;
    std::array<ColumnView, 3> columns;
  };
  std::optional<MappedDataset> map_dataset(std::size_t part, const std::string& dataset,
                                           int components, double scale);
  void open_parts(const std::vector<std::string>& paths);
  void decide_layout(hid_t file0, const Part& ref);
  void select_fields(const Part& ref, const ReadOptions& options);
  void check_part(const Part& part);
  hid_t part_file(std::size_t part);
  // Rows [first, first + count) of `dataset`; component c goes to dst[c] (skipped where null)
  // times `scale`.
  void read_rows(std::size_t part, const std::string& dataset, const Shape& shape,
                 std::uint64_t first, std::uint64_t count, const std::array<double*, 3>& dst,
                 double scale = 1.0);
  void read_span(const PartSpan& span, ParticleBatch& b);

  int type_;
  SnapshotInfo info_;
  Layout layout_;
  std::vector<Part> parts_;
  std::vector<std::uint64_t> counts_;
  std::vector<FieldRead> fields_;
  ColumnLabels labels_;
  // A block of rows as read (read_rows), before conversion and de-interleaving, kept between
  // reads: float where the file's values fit in one, double otherwise.
  std::vector<float> scratch_f_;
  std::vector<double> scratch_d_;
  std::size_t open_part_ = SIZE_MAX;
  Hid open_file_;
};

Hdf5Reader::Hdf5Reader(const std::vector<std::string>& paths, const ReadOptions& options)
    : type_(options.particle_type) {
  if (type_ < 0) throw InputError(paths.front(), "", -1, "particle type must be >= 0");
  const CrashGuard guard(paths.front());
  layout_.group = fmt::format("PartType{}", type_);
  open_parts(paths);

  const Hid file0 = open_file(parts_.front().path);
  std::size_t ref = 0;  // the first part holding particles of the type
  while (ref + 1 < parts_.size() && parts_[ref].count == 0) ++ref;
  decide_layout(file0.get(), parts_[ref]);
  if (!options.density) layout_.density.clear();
  select_fields(parts_[ref], options);
  for (const Part& p : parts_)
    if (p.count > 0) check_part(p);

  const std::string& g = layout_.group;
  labels_.position = g + "/Coordinates";
  labels_.h = g + "/" + layout_.hsml;
  labels_.mass =
      layout_.mass.empty() ? fmt::format("Header/MassTable[{}]", type_) : g + "/" + layout_.mass;
  labels_.density = g + "/" + layout_.density;
  for (const FieldRead& f : fields_)
    for (const std::string& t : f.targets)
      if (!t.empty()) labels_.fields[t] = g + "/" + f.dataset;
  info_.format = layout_.format;
  info_.hsml_convention = layout_.convention;
}

void Hdf5Reader::open_parts(const std::vector<std::string>& paths) {
  Header h0;
  {
    const Hid f = open_file(paths.front());
    h0 = read_header(f.get(), paths.front());
  }
  if (static_cast<std::size_t>(type_) >= h0.this_file.size())
    throw InputError(
        paths.front(), "Header/NumPart_ThisFile", -1,
        fmt::format("lists {} particle types; type {} asked for", h0.this_file.size(), type_));
  if (!(h0.num_files >= 0.0 && h0.num_files <= 1e6 && h0.num_files == std::floor(h0.num_files)))
    throw InputError(paths.front(), "Header/NumFilesPerSnapshot", -1,
                     fmt::format("is {}, not a file count", h0.num_files));
  info_.files = snapshot_part_paths(paths, static_cast<std::uint64_t>(h0.num_files),
                                    "Header/NumFilesPerSnapshot");
  check_box_size(paths.front(), "Header/BoxSize", h0.box_size);
  info_.box_size = h0.box_size;
  info_.time = h0.time;
  info_.redshift = h0.redshift;

  const std::size_t ntypes = h0.this_file.size();
  std::vector<std::vector<std::uint64_t>> per_type(ntypes);
  for (std::size_t i = 0; i < info_.files.size(); ++i) {
    Header h = h0;
    if (i > 0) {
      const CrashGuard guard(info_.files[i]);
      const Hid f = open_file(info_.files[i]);
      h = read_header(f.get(), info_.files[i]);
    }
    for (std::size_t t = 0; t < ntypes; ++t)
      per_type[t].push_back(count_at(h.this_file, t, info_.files[i], "Header/NumPart_ThisFile"));
    parts_.push_back({info_.files[i], per_type[type_].back(), at_or_zero(h.mass_table, type_)});
    counts_.push_back(parts_.back().count);
  }
  // NumPart_Total (+ HighWord << 32) must equal the sum of NumPart_ThisFile over the parts.
  for (std::size_t t = 0; t < std::min(ntypes, h0.total.size()); ++t) {
    const std::uint64_t high =
        count_at(h0.high_word, t, paths.front(), "Header/NumPart_Total_HighWord");
    if (high >= (1u << 20))
      throw InputError(paths.front(), fmt::format("Header/NumPart_Total_HighWord[{}]", t), -1,
                       fmt::format("is {}, not a particle count", high));
    const std::uint64_t total =
        count_at(h0.total, t, paths.front(), "Header/NumPart_Total") + (high << 32);
    check_total_count(info_.files, per_type[t], total, fmt::format("Header/NumPart_Total[{}]", t),
                      fmt::format("Header/NumPart_ThisFile[{}]", t));
  }
  for (const std::uint64_t c : counts_) info_.count += c;
}

void Hdf5Reader::decide_layout(hid_t file0, const Part& ref) {
  const Hid f = open_file(ref.path);
  const std::string& g = layout_.group;
  auto has = [&](const char* name) { return exists(f.get(), g + "/" + name); };
  const bool swift = exists(file0, "HydroScheme") || has("SmoothingLengths");
  if (swift) {
    layout_.format = "swift-hdf5";
    layout_.hsml = "SmoothingLengths";
    double gamma = kCubicSplineGamma;
    std::string source = "the cubic spline's; /HydroScheme has no \"Kernel gamma\"";
    if (auto a = attribute(file0, "HydroScheme", "Kernel gamma")) {
      gamma = (*a)[0];
      source = "from /HydroScheme \"Kernel gamma\"";
    }
    if (!std::isfinite(gamma) || gamma <= 0)
      throw InputError(ref.path, "HydroScheme/Kernel gamma", -1, fmt::format("is {}", gamma));
    layout_.h_factor = gamma / 2.0;
    layout_.convention = fmt::format(
        "SWIFT SmoothingLengths is h_SWIFT with kernel support gamma*h_SWIFT, gamma = {} ({}); "
        "h = gamma*h_SWIFT/2",
        gamma, source);
  } else {
    const bool eagle = exists(file0, "Constants") || exists(file0, "RuntimePars");
    layout_.format = eagle ? "eagle-hdf5" : "gadget-hdf5";
    layout_.hsml = "SmoothingLength";
    layout_.h_factor = 0.5;
    layout_.convention = fmt::format("{} SmoothingLength is the kernel support radius H; h = H/2",
                                     eagle ? "EAGLE" : "GADGET");
  }
  if (ref.count == 0) return;  // no particles of the type: nothing more to decide
  for (const char* name : {"Density", "Densities"})
    if (has(name)) {
      layout_.density = name;
      break;
    }
  for (const char* name : {"Masses", "Mass"})
    if (has(name)) {
      layout_.mass = name;
      break;
    }
}

void Hdf5Reader::select_fields(const Part& ref, const ReadOptions& options) {
  if (ref.count == 0) return;
  const Hid f = open_file(ref.path);
  const std::string& g = layout_.group;
  const std::vector<std::string> core = {"Coordinates", "SmoothingLength", "SmoothingLengths",
                                         "Density",     "Densities",       "Masses",
                                         "Mass"};
  auto is_core = [&](const std::string& n) {
    return std::find(core.begin(), core.end(), n) != core.end();
  };
  std::map<std::string, Shape> available;
  for (const std::string& name : group_members(f.get(), g)) {
    if (is_core(name)) continue;
    const auto shape = per_particle_shape(f.get(), g + "/" + name, ref.count);
    if (!shape) continue;
    available[name] = *shape;
    if (shape->components == 1) {
      info_.available_fields.push_back(name);
    } else {
      for (const char* axis : kAxes) info_.available_fields.push_back(name + "." + axis);
    }
  }

  std::map<std::string, FieldRead> wanted;
  auto want = [&](const std::string& dataset, int component) {
    FieldRead& fr = wanted[dataset];
    fr.dataset = dataset;
    fr.shape = available.at(dataset);
    if (fr.shape.components == 1) {
      fr.targets[0] = dataset;
      return;
    }
    for (int c = 0; c < 3; ++c)
      if (component < 0 || component == c) fr.targets[c] = dataset + "." + kAxes[c];
  };
  for (const std::string& name : options.fields) {
    if (name == "*") {
      for (const auto& [dataset, shape] : available) want(dataset, -1);
    } else if (available.count(name)) {
      want(name, -1);
    } else if (is_core(name)) {
      continue;  // read into the core columns anyway
    } else {
      const auto dot = name.rfind('.');
      const std::string base = dot == std::string::npos ? name : name.substr(0, dot);
      const std::string axis = dot == std::string::npos ? "" : name.substr(dot + 1);
      const int c = axis == "x" ? 0 : axis == "y" ? 1 : axis == "z" ? 2 : -1;
      if (c < 0 || !available.count(base) || available.at(base).components != 3) {
        std::string list;
        for (const std::string& a : info_.available_fields) list += (list.empty() ? "" : " ") + a;
        throw InputError(ref.path, g + "/" + name, -1,
                         "requested field not found; available: " + list);
      }
      want(base, c);
    }
  }
  for (auto& [dataset, fr] : wanted) fields_.push_back(fr);
}

void Hdf5Reader::check_part(const Part& part) {
  const CrashGuard guard(part.path);
  const Hid f = open_file(part.path);
  const std::string& g = layout_.group;
  auto require = [&](const std::string& dataset, int components) {
    const std::string path = g + "/" + dataset;
    if (!exists(f.get(), path)) throw InputError(part.path, path, -1, "required dataset missing");
    const auto shape = per_particle_shape(f.get(), path, part.count);
    if (!shape || shape->components != components)
      throw InputError(part.path, path, -1,
                       fmt::format("expected an integer or IEEE float ({}{}) dataset, {} rows = "
                                   "Header/NumPart_ThisFile[{}]",
                                   part.count, components == 3 ? ", 3" : "", part.count, type_));
  };
  require("Coordinates", 3);
  require(layout_.hsml, 1);
  if (!layout_.density.empty()) require(layout_.density, 1);
  if (!layout_.mass.empty()) {
    require(layout_.mass, 1);
  } else if (!std::isfinite(part.mass_table) || part.mass_table <= 0) {
    throw InputError(
        part.path, g + "/Masses", -1,
        fmt::format("missing, and Header/MassTable[{}] is {} (no mass)", type_, part.mass_table));
  }
  for (const FieldRead& fr : fields_) require(fr.dataset, fr.shape.components);
}

hid_t Hdf5Reader::part_file(std::size_t part) {
  if (open_part_ != part) {
    open_file_.reset();
    open_file_ = open_file(parts_[part].path);
    open_part_ = part;
  }
  return open_file_.get();
}

namespace {

// dst[c][i] = scale · rows[components·i + c] on threads (a serial pass was a third of reading).
template <class T>
void split_rows(const T* rows, int components, std::size_t count, const std::array<double*, 3>& dst,
                double scale) {
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, count, 65536), [&](const auto& r) {
    for (int c = 0; c < components; ++c) {
      double* out = dst[c];
      if (out == nullptr) continue;
      if (scale == 1.0) {
        for (std::size_t i = r.begin(); i < r.end(); ++i) out[i] = rows[components * i + c];
      } else {
        for (std::size_t i = r.begin(); i < r.end(); ++i)
          out[i] = scale * double(rows[components * i + c]);
      }
    }
  });
}

// Rows of at most this many go through the scratch arrays at a time (1.5 MiB of (n,3) doubles,
// cached): a scratch holding a whole column was written once, so that each read faulted in fresh
// pages for it, serially — 96 MiB for 4·10⁶ positions in double, most of the read's time on the
// VMs measured (bench/results/column_cpu.md).
constexpr std::uint64_t kBlockRows = 1 << 16;

// Rows per block for a dataset: kBlockRows, or the least multiple of its chunks' rows above that,
// with blocks starting at multiples of it, so that no chunk of a compressed file is inflated twice.
std::uint64_t block_rows(hid_t dataset) {
  const Hid plist(H5Dget_create_plist(dataset), H5Pclose);
  hsize_t chunk[2] = {0, 0};
  if (!plist.valid() || H5Pget_layout(plist.get()) != H5D_CHUNKED ||
      H5Pget_chunk(plist.get(), 2, chunk) < 1 || chunk[0] == 0)
    return kBlockRows;
  return (kBlockRows + chunk[0] - 1) / chunk[0] * chunk[0];
}

}  // namespace

void Hdf5Reader::read_rows(std::size_t part, const std::string& dataset, const Shape& shape,
                           std::uint64_t first, std::uint64_t count,
                           const std::array<double*, 3>& dst, double scale) {
  const hid_t file = part_file(part);
  const std::string path = layout_.group + "/" + dataset;
  QuietErrors quiet;
  Hid d(H5Dopen2(file, path.c_str(), H5P_DEFAULT), H5Dclose);
  if (!d.valid()) throw InputError(parts_[part].path, path, -1, "cannot open dataset");
  Hid fspace(H5Dget_space(d.get()), H5Sclose);
  const int components = shape.components;
  // Values stored in at most 4 bytes (float32, half, small integers) are read as float, which
  // holds them exactly; anything wider as double.
  Hid type(H5Dget_type(d.get()), H5Tclose);
  bool narrow = false;
  if (type.valid() && H5Tget_class(type.get()) == H5T_FLOAT) {
    std::size_t spos, epos, esize, mpos, msize;  // float's own fields: 8 and 23 bits
    narrow = H5Tget_fields(type.get(), &spos, &epos, &esize, &mpos, &msize) >= 0 && esize <= 8 &&
             msize <= 23;
  } else if (type.valid()) {
    narrow = H5Tget_class(type.get()) == H5T_INTEGER && H5Tget_size(type.get()) <= 2;
  }
  // A column stored as double goes straight to its destination, in one read.
  const bool direct = !narrow && components == 1 && dst[0] != nullptr;
  const std::uint64_t block = direct ? count : block_rows(d.get());
  if (!direct) {
    const std::size_t rows = std::size_t(std::min(block, count)) * components;
    if (narrow && scratch_f_.size() < rows) scratch_f_.resize(rows);
    if (!narrow && scratch_d_.size() < rows) scratch_d_.resize(rows);
  }
  for (std::uint64_t at = first; at < first + count;) {
    const std::uint64_t end = std::min(first + count, (at / block + 1) * block);
    const hsize_t start[2] = {at, 0};
    const hsize_t rows[2] = {end - at, static_cast<hsize_t>(components)};
    const hsize_t total = rows[0] * rows[1];
    Hid mspace(H5Screate_simple(1, &total, nullptr), H5Sclose);
    const std::size_t o = std::size_t(at - first);
    void* out = direct   ? static_cast<void*>(dst[0] + o)
                : narrow ? static_cast<void*>(scratch_f_.data())
                         : static_cast<void*>(scratch_d_.data());
    if (H5Sselect_hyperslab(fspace.get(), H5S_SELECT_SET, start, nullptr, rows, nullptr) < 0 ||
        H5Dread(d.get(), narrow ? H5T_NATIVE_FLOAT : H5T_NATIVE_DOUBLE, mspace.get(), fspace.get(),
                H5P_DEFAULT, out) < 0)
      throw InputError(parts_[part].path, path, static_cast<std::int64_t>(at),
                       fmt::format("reading {} rows failed (corrupt or truncated file?)", rows[0]));
    std::array<double*, 3> to{};
    for (int c = 0; c < components; ++c) to[c] = dst[c] ? dst[c] + o : nullptr;
    if (narrow)
      split_rows(scratch_f_.data(), components, rows[0], to, scale);
    else if (!direct)
      split_rows(scratch_d_.data(), components, rows[0], to, scale);
    else if (scale != 1.0)
      split_rows(to[0], 1, rows[0], to, scale);  // in place: each element read before written
    at = end;
  }
}

void Hdf5Reader::read_span(const PartSpan& s, ParticleBatch& b) {
  const CrashGuard guard(parts_[s.part].path);
  const std::size_t o = s.out_offset, n = s.count;
  auto at = [&](std::vector<double>& column) { return column.data() + o; };
  // An (n,3) dataset is read whole (one hyperslab: a compressed file's chunks are inflated once).
  read_rows(s.part, "Coordinates", {2, 3}, s.first, n, {at(b.x), at(b.y), at(b.z)});
  read_rows(s.part, layout_.hsml, {1, 1}, s.first, n, {at(b.h)}, layout_.h_factor);
  if (layout_.mass.empty()) {
    std::fill_n(b.mass.begin() + o, n, parts_[s.part].mass_table);
  } else {
    read_rows(s.part, layout_.mass, {1, 1}, s.first, n, {at(b.mass)});
  }
  if (!layout_.density.empty())
    read_rows(s.part, layout_.density, {1, 1}, s.first, n, {at(b.density)});
  for (const FieldRead& fr : fields_) {
    std::array<double*, 3> dst{};
    for (int c = 0; c < fr.shape.components; ++c)
      if (!fr.targets[c].empty()) dst[c] = at(b.fields[fr.targets[c]]);
    read_rows(s.part, fr.dataset, fr.shape, s.first, n, dst);
  }
}

ParticleBatch Hdf5Reader::read(std::uint64_t first, std::uint64_t n) {
  const std::vector<PartSpan> spans = split_range(counts_, first, n);
  ParticleBatch b;
  for (const FieldRead& fr : fields_)
    for (const std::string& t : fr.targets)
      if (!t.empty()) b.fields[t];
  if (!layout_.density.empty()) resize_on_huge_pages(b.density, n);
  b.resize(n);
  for (const PartSpan& s : spans) {
    read_span(s, b);
    validate_particles(b, s.out_offset, s.count, parts_[s.part].path, s.first, labels_);
  }
  return b;
}

// A dataset can be read where it lies when HDF5 stores it as one contiguous run of native
// float32 or float64 values (no chunks, filters or external files; the dataset's raw data
// allocated). The mapped first and last rows are checked against HDF5's own read of them, so
// that a layout this code does not know (a user block shifting the addresses) falls back to
// reading instead of reading wrong values.
std::optional<Hdf5Reader::MappedDataset> Hdf5Reader::map_dataset(std::size_t part,
                                                                 const std::string& dataset,
                                                                 int components, double scale) {
  const hid_t file = part_file(part);
  const std::string path = layout_.group + "/" + dataset;
  const std::uint64_t count = parts_[part].count;
  QuietErrors quiet;
  Hid d(H5Dopen2(file, path.c_str(), H5P_DEFAULT), H5Dclose);
  if (!d.valid()) return std::nullopt;
  Hid dcpl(H5Dget_create_plist(d.get()), H5Pclose);
  Hid type(H5Dget_type(d.get()), H5Tclose);
  if (!dcpl.valid() || !type.valid() || H5Pget_layout(dcpl.get()) != H5D_CONTIGUOUS ||
      H5Pget_nfilters(dcpl.get()) != 0 || H5Pget_external_count(dcpl.get()) != 0)
    return std::nullopt;
  const bool f32 = H5Tequal(type.get(), H5T_NATIVE_FLOAT) > 0;
  const bool f64 = H5Tequal(type.get(), H5T_NATIVE_DOUBLE) > 0;
  if (!f32 && !f64) return std::nullopt;
  const haddr_t offset = H5Dget_offset(d.get());
  if (offset == HADDR_UNDEF) return std::nullopt;
  const std::size_t value = f32 ? 4 : 8, row = value * std::size_t(components);
  MappedDataset out;
  out.mapping = std::make_shared<const FileMapping>(parts_[part].path, offset, count * row);
  for (int c = 0; c < components; ++c) {
    const unsigned char* at = out.mapping->data() + value * std::size_t(c);
    out.columns[c] = f32 ? ColumnView::of(reinterpret_cast<const float*>(at), row, scale)
                         : ColumnView::of(reinterpret_cast<const double*>(at), row, scale);
  }
  Hid fspace(H5Dget_space(d.get()), H5Sclose);
  for (const std::uint64_t r : {std::uint64_t(0), count - 1}) {
    double got[3] = {};
    const hsize_t start[2] = {r, 0}, rows[2] = {1, hsize_t(components)};
    const hsize_t n = hsize_t(components);
    Hid mspace(H5Screate_simple(1, &n, nullptr), H5Sclose);
    if (H5Sselect_hyperslab(fspace.get(), H5S_SELECT_SET, start, nullptr, rows, nullptr) < 0 ||
        H5Dread(d.get(), H5T_NATIVE_DOUBLE, mspace.get(), fspace.get(), H5P_DEFAULT, got) < 0)
      return std::nullopt;
    for (int c = 0; c < components; ++c) {
      const double mapped = out.columns[c][r], read = scale * got[c];
      if (!(mapped == read || (std::isnan(mapped) && std::isnan(read)))) return std::nullopt;
    }
  }
  return out;
}

std::optional<SnapshotReader::Mapped> Hdf5Reader::map() {
  Mapped out;
  auto mappings = std::make_shared<std::vector<std::shared_ptr<const FileMapping>>>();
  for (std::size_t p = 0; p < parts_.size(); ++p) {
    const CrashGuard guard(parts_[p].path);
    ParticleColumns c;
    c.count = parts_[p].count;
    if (c.count > 0) {
      const auto pos = map_dataset(p, "Coordinates", 3, 1.0);
      const auto h = pos ? map_dataset(p, layout_.hsml, 1, layout_.h_factor) : std::nullopt;
      const auto m =
          h && !layout_.mass.empty() ? map_dataset(p, layout_.mass, 1, 1.0) : std::nullopt;
      if (!pos || !h || (!layout_.mass.empty() && !m)) return std::nullopt;
      c.x = pos->columns[0], c.y = pos->columns[1], c.z = pos->columns[2];
      c.h = h->columns[0];
      c.mass = m ? m->columns[0] : ColumnView::constant(parts_[p].mass_table);
      for (const auto* d : {&*pos, &*h}) mappings->push_back(d->mapping);
      if (m) mappings->push_back(m->mapping);
      validate_columns(c, parts_[p].path, labels_);
    }
    out.parts.push_back(c);
  }
  out.mapping = std::move(mappings);
  return out;
}

}  // namespace

std::unique_ptr<SnapshotReader> open_hdf5_snapshot(const std::vector<std::string>& paths,
                                                   const ReadOptions& options) {
  return std::make_unique<Hdf5Reader>(paths, options);
}

}  // namespace sphstream::formats
