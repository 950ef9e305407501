// Reader and writer of the sphstream raw format (raw_format.h, RAW_FORMAT.md). The reader parses
// the header and column table of each file at open(), checks the file size against the table, and
// reads column ranges with one fread per column per read(first, n).
#include "formats/raw_format.h"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <set>
#include <stdexcept>

#include "formats/atomic_file.h"
#include "formats/input_error.h"
#include "formats/validate.h"

namespace sphstream::formats {

namespace {

constexpr std::uint32_t kVersion = 1;
constexpr std::uint32_t kFloat64 = 1, kFloat32 = 2;
constexpr std::size_t kHeaderBytes = 24, kEntryBytes = 32;

template <typename U>
U get_le(const unsigned char* p) {
  U v = 0;
  for (std::size_t i = 0; i < sizeof(U); ++i) v |= static_cast<U>(p[i]) << (8 * i);
  return v;
}
template <typename U>
void put_le(std::vector<unsigned char>& out, U v) {
  for (std::size_t i = 0; i < sizeof(U); ++i)
    out.push_back(static_cast<unsigned char>(v >> (8 * i)));
}

using FilePtr = std::unique_ptr<std::FILE, int (*)(std::FILE*)>;

FilePtr open_read(const std::string& path) {
  FilePtr f(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!f) throw InputError(path, "", -1, std::string("cannot open: ") + std::strerror(errno));
  return f;
}

void read_at(std::FILE* f, const std::string& path, std::uint64_t offset, void* out, std::size_t n,
             const std::string& what) {
  if (::fseeko(f, static_cast<off_t>(offset), SEEK_SET) != 0 || std::fread(out, 1, n, f) != n)
    throw InputError(
        path, what, -1,
        fmt::format("truncated or unreadable: expected {} bytes at byte {}", n, offset));
}

struct RawColumn {
  std::string name;
  std::uint32_t type = kFloat64;
  std::uint64_t offset = 0;  // first data byte
  std::size_t elem_size = 8;
};

struct RawPart {
  std::string path;
  std::uint64_t count = 0;
  std::vector<RawColumn> columns;
  const RawColumn* find(const std::string& name) const {
    for (const RawColumn& c : columns)
      if (c.name == name) return &c;
    return nullptr;
  }
};

RawPart scan(const std::string& path) {
  const FilePtr f = open_read(path);
  RawPart part;
  part.path = path;
  unsigned char header[kHeaderBytes];
  read_at(f.get(), path, 0, header, kHeaderBytes, "header");
  if (!is_raw_magic(header, kHeaderBytes))
    throw InputError(path, "magic", -1, "not a sphstream raw file (expected \"SPHSRAW\\0\")");
  const auto version = get_le<std::uint32_t>(header + 8);
  if (version != kVersion)
    throw InputError(path, "version", -1,
                     fmt::format("is {}; this reader knows version {}", version, kVersion));
  const auto ncolumns = get_le<std::uint32_t>(header + 12);
  part.count = get_le<std::uint64_t>(header + 16);
  if (ncolumns > 65536 || part.count > (std::uint64_t{1} << 56))
    throw InputError(path, "header", -1,
                     fmt::format("implausible: {} columns, {} particles", ncolumns, part.count));

  std::vector<unsigned char> table(kEntryBytes * ncolumns);
  read_at(f.get(), path, kHeaderBytes, table.data(), table.size(), "column table");
  std::uint64_t offset = kHeaderBytes + table.size();
  std::set<std::string> seen;
  for (std::uint32_t k = 0; k < ncolumns; ++k) {
    const unsigned char* e = table.data() + kEntryBytes * k;
    RawColumn c;
    c.name.assign(reinterpret_cast<const char*>(e),
                  strnlen(reinterpret_cast<const char*>(e), kRawNameBytes));
    c.type = get_le<std::uint32_t>(e + 24);
    const std::string label = c.name.empty() ? fmt::format("column {}", k) : c.name;
    if (c.name.empty() || !seen.insert(c.name).second)
      throw InputError(path, label, -1, "column name empty or repeated");
    if (c.type != kFloat64 && c.type != kFloat32)
      throw InputError(path, label, -1,
                       fmt::format("unknown element type {} (1 = float64, 2 = float32)", c.type));
    c.elem_size = c.type == kFloat64 ? 8 : 4;
    c.offset = offset;
    offset += part.count * c.elem_size;
    part.columns.push_back(c);
  }
  const auto size = static_cast<std::uint64_t>(std::filesystem::file_size(path));
  for (const RawColumn& c : part.columns)
    if (c.offset + part.count * c.elem_size > size)
      throw InputError(path, c.name, -1,
                       fmt::format("truncated: the column needs bytes {}..{}, the file ends at "
                                   "byte {}",
                                   c.offset, c.offset + part.count * c.elem_size, size));
  if (size != offset)
    throw InputError(path, "", -1,
                     fmt::format("{} bytes after the last column (count or column table wrong?)",
                                 size - offset));
  for (const char* name : {"x", "y", "z", "h", "mass"})
    if (!part.find(name)) throw InputError(path, name, -1, "required column missing");
  return part;
}

bool is_core(const std::string& name) {
  return name == "x" || name == "y" || name == "z" || name == "h" || name == "mass" ||
         name == "density";
}

class RawReader final : public SnapshotReader {
 public:
  RawReader(const std::vector<std::string>& paths, const ReadOptions& options) {
    if (options.particle_type != 0)
      throw InputError(paths.front(), "", -1,
                       fmt::format("raw files hold one particle type; type {} asked for",
                                   options.particle_type));
    for (const std::string& p : paths) parts_.push_back(scan(p));
    const RawPart& ref = parts_.front();
    for (const RawPart& p : parts_) {
      for (const RawColumn& c : ref.columns)
        if (!p.find(c.name))
          throw InputError(p.path, c.name, -1, "column missing (present in " + ref.path + ")");
      for (const RawColumn& c : p.columns)
        if (!ref.find(c.name)) throw InputError(p.path, c.name, -1, "column absent in " + ref.path);
      counts_.push_back(p.count);
      info_.count += p.count;
    }
    info_.files = paths;
    info_.format = "raw";
    info_.hsml_convention = "raw h is the sphstream h (kernel support 2h); used as stored";
    density_ = options.density && ref.find("density") != nullptr;
    for (const RawColumn& c : ref.columns)
      if (!is_core(c.name)) info_.available_fields.push_back(c.name);
    for (const std::string& name : options.fields) {
      if (name == "*") {
        fields_ = info_.available_fields;
      } else if (is_core(name) || name == "SmoothingLength" || name == "Masses" ||
                 name == "Density") {
        continue;
      } else if (ref.find(name)) {
        if (std::find(fields_.begin(), fields_.end(), name) == fields_.end())
          fields_.push_back(name);
      } else {
        std::string list;
        for (const std::string& a : info_.available_fields) list += (list.empty() ? "" : " ") + a;
        throw InputError(ref.path, name, -1, "requested column not found; available: " + list);
      }
    }
    labels_.axes = {"x", "y", "z"};
    labels_.h = std::string(1, 'h');  // not = "h": GCC 12 -Wrestrict false positive
    labels_.mass = "mass";
    labels_.density = "density";
  }

  const SnapshotInfo& info() const override { return info_; }

  ParticleBatch read(std::uint64_t first, std::uint64_t n) override {
    const std::vector<PartSpan> spans = split_range(counts_, first, n);
    ParticleBatch b;
    for (const std::string& name : fields_) b.fields[name];
    if (density_) b.density.resize(n);
    b.resize(n);
    for (const PartSpan& s : spans) {
      const RawPart& p = parts_[s.part];
      const FilePtr f = open_read(p.path);
      auto column = [&](const std::string& name, std::vector<double>& dst) {
        read_column(f.get(), p, *p.find(name), s.first, s.count, dst.data() + s.out_offset);
      };
      column("x", b.x);
      column("y", b.y);
      column("z", b.z);
      column("h", b.h);
      column("mass", b.mass);
      if (density_) column("density", b.density);
      for (const std::string& name : fields_) column(name, b.fields[name]);
      validate_particles(b, s.out_offset, s.count, p.path, s.first, labels_);
    }
    return b;
  }

 private:
  void read_column(std::FILE* f, const RawPart& p, const RawColumn& c, std::uint64_t first,
                   std::uint64_t count, double* out) {
    bytes_.resize(count * c.elem_size);
    read_at(f, p.path, c.offset + first * c.elem_size, bytes_.data(), bytes_.size(), c.name);
    const unsigned char* src = bytes_.data();
    if (c.type == kFloat64) {
      for (std::size_t i = 0; i < count; ++i)
        out[i] = std::bit_cast<double>(get_le<std::uint64_t>(src + 8 * i));
    } else {
      for (std::size_t i = 0; i < count; ++i)
        out[i] = std::bit_cast<float>(get_le<std::uint32_t>(src + 4 * i));
    }
  }

  SnapshotInfo info_;
  std::vector<RawPart> parts_;
  std::vector<std::uint64_t> counts_;
  bool density_ = false;
  std::vector<std::string> fields_;
  ColumnLabels labels_;
  std::vector<unsigned char> bytes_;
};

}  // namespace

bool is_raw_magic(const unsigned char* bytes, std::size_t n) {
  return n >= sizeof kRawMagic && std::memcmp(bytes, kRawMagic, sizeof kRawMagic) == 0;
}

std::unique_ptr<SnapshotReader> open_raw_snapshot(const std::vector<std::string>& paths,
                                                  const ReadOptions& options) {
  return std::make_unique<RawReader>(paths, options);
}

void write_raw(const std::string& path, const ParticleBatch& batch) {
  const std::size_t n = batch.size();
  std::vector<std::pair<std::string, const std::vector<double>*>> columns = {
      {"x", &batch.x}, {"y", &batch.y}, {"z", &batch.z}, {"h", &batch.h}, {"mass", &batch.mass}};
  if (batch.has_density()) columns.emplace_back("density", &batch.density);
  for (const auto& [name, values] : batch.fields) columns.emplace_back(name, &values);
  std::set<std::string> names;
  for (const auto& [name, values] : columns) {
    if (values->size() != n)
      throw std::invalid_argument(fmt::format("write_raw {}: column {} has {} values, x has {}",
                                              path, name, values->size(), n));
    if (name.empty() || name.size() > kRawNameBytes || !names.insert(name).second)
      throw std::invalid_argument(
          fmt::format("write_raw {}: column name '{}' empty, repeated or over {} bytes", path, name,
                      kRawNameBytes));
  }

  std::vector<unsigned char> head(kRawMagic, kRawMagic + sizeof kRawMagic);
  put_le<std::uint32_t>(head, kVersion);
  put_le<std::uint32_t>(head, static_cast<std::uint32_t>(columns.size()));
  put_le<std::uint64_t>(head, n);
  for (const auto& [name, values] : columns) {
    std::string padded = name;
    padded.resize(kRawNameBytes, '\0');
    head.insert(head.end(), padded.begin(), padded.end());
    put_le<std::uint32_t>(head, kFloat64);
    put_le<std::uint32_t>(head, 0);
  }

  AtomicFile file(path);
  FilePtr f(std::fopen(file.temp_path().c_str(), "wb"), &std::fclose);
  if (!f) throw std::runtime_error(file.temp_path() + ": cannot create: " + std::strerror(errno));
  bool ok = std::fwrite(head.data(), 1, head.size(), f.get()) == head.size();
  std::vector<unsigned char> le;
  for (const auto& [name, values] : columns) {
    if constexpr (std::endian::native == std::endian::little) {
      ok = ok && std::fwrite(values->data(), sizeof(double), n, f.get()) == n;
    } else {
      le.clear();
      for (const double v : *values) put_le<std::uint64_t>(le, std::bit_cast<std::uint64_t>(v));
      ok = ok && std::fwrite(le.data(), 1, le.size(), f.get()) == le.size();
    }
  }
  ok = std::fclose(f.release()) == 0 && ok;
  if (!ok) throw std::runtime_error(file.temp_path() + ": write failed: " + std::strerror(errno));
  file.commit();
}

}  // namespace sphstream::formats
