// GADGET binary snapshot reader (formats 1 and 2), see gadget_binary_reader.h. open() scans every
// part's record structure (markers checked, nothing but the header read), classifies each block
// (rows per particle type, components, element size from the record length) and checks that the
// blocks the selected type needs are there; read(first, n) then preads the wanted rows of each
// block and converts them to double.
#include "formats/gadget_binary_reader.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cerrno>
#include <cmath>
#include <cstring>

#include "formats/input_error.h"
#include "formats/validate.h"

namespace sphstream::formats {

namespace {

constexpr int kTypes = 6;
constexpr std::uint32_t kHeaderBytes = 256;

// A file opened for positioned reads; `swap` says whether its byte order differs from ours.
class InputFile {
 public:
  explicit InputFile(std::string path) : path_(std::move(path)) {
    fd_ = ::open(path_.c_str(), O_RDONLY | O_CLOEXEC);
    struct stat st {};
    if (fd_ < 0 || ::fstat(fd_, &st) != 0)
      throw InputError(path_, "", -1, std::string("cannot open: ") + std::strerror(errno));
    size_ = static_cast<std::uint64_t>(st.st_size);
  }
  ~InputFile() {
    if (fd_ >= 0) ::close(fd_);
  }
  InputFile(const InputFile&) = delete;
  InputFile& operator=(const InputFile&) = delete;

  const std::string& path() const { return path_; }
  std::uint64_t size() const { return size_; }

  // Exactly n bytes at `offset`; InputError naming `block` if the file ends before.
  void read(std::uint64_t offset, void* out, std::size_t n, const std::string& block) const {
    auto* p = static_cast<unsigned char*>(out);
    while (n > 0) {
      const ssize_t got = ::pread(fd_, p, n, static_cast<off_t>(offset));
      if (got < 0 && errno == EINTR) continue;
      if (got <= 0)
        throw InputError(
            path_, block, -1,
            fmt::format("truncated or unreadable: expected {} more bytes at byte {}", n, offset));
      p += got;
      n -= static_cast<std::size_t>(got);
      offset += static_cast<std::uint64_t>(got);
    }
  }

 private:
  std::string path_;
  int fd_ = -1;
  std::uint64_t size_ = 0;
};

template <typename U>
U load(const unsigned char* p, bool swap) {
  U v;
  std::memcpy(&v, p, sizeof v);
  if (swap) {
    if constexpr (sizeof(U) == 4) v = __builtin_bswap32(v);
    if constexpr (sizeof(U) == 8) v = __builtin_bswap64(v);
  }
  return v;
}
double load_f64(const unsigned char* p, bool swap) {
  return std::bit_cast<double>(load<std::uint64_t>(p, swap));
}

// The 256-byte GADGET header (io.c io_header): npart[6] i4, massarr[6] f8, time f8, redshift f8,
// flag_sfr i4, flag_feedback i4, npartTotal[6] u4 at 96, flag_cooling i4, num_files i4 at 124,
// BoxSize f8 at 128, Omega0, OmegaLambda, HubbleParam f8, flag_stellarage, flag_metals i4,
// npartTotalHighWord[6] u4 at 168, flag_entropy_instead_u i4 at 192, then padding.
struct Header {
  std::array<std::uint64_t, kTypes> npart{};
  std::array<double, kTypes> massarr{};
  std::array<std::uint64_t, kTypes> total{};  // npartTotal + (npartTotalHighWord << 32)
  double time = 0, redshift = 0, box_size = 0;
  std::int64_t num_files = 1;
};

Header parse_header(const unsigned char* b, bool swap) {
  Header h;
  for (int t = 0; t < kTypes; ++t) {
    h.npart[t] = load<std::uint32_t>(b + 4 * t, swap);
    h.massarr[t] = load_f64(b + 24 + 8 * t, swap);
    h.total[t] = load<std::uint32_t>(b + 96 + 4 * t, swap) +
                 (static_cast<std::uint64_t>(load<std::uint32_t>(b + 168 + 4 * t, swap)) << 32);
  }
  h.time = load_f64(b + 72, swap);
  h.redshift = load_f64(b + 80, swap);
  h.num_files = static_cast<std::int32_t>(load<std::uint32_t>(b + 124, swap));
  h.box_size = load_f64(b + 128, swap);
  return h;
}

// One data block: where its bytes are and how its rows map to particle types.
struct Block {
  std::string name;  // label without padding: "POS", "HSML"
  std::uint64_t offset = 0, bytes = 0;
  bool usable = false;  // classified: components, element size and rows known
  int components = 1, elem_size = 8;
  bool integer = false;
  std::array<std::int64_t, kTypes> first_row{};  // row of each type's first particle; -1: absent
};

struct Part {
  std::string path;
  bool swap = false;
  int format = 1;
  Header header;
  std::vector<Block> blocks;
  std::string last_block;  // for "the file ends after block X"

  const Block* find(const std::string& name) const {
    for (const Block& b : blocks)
      if (b.name == name) return &b;
    return nullptr;
  }
};

// The record at `offset`: returns its data offset and length, checking both markers.
std::pair<std::uint64_t, std::uint32_t> record(const InputFile& f, bool swap, std::uint64_t offset,
                                               const std::string& block) {
  if (offset + 4 > f.size())
    throw InputError(f.path(), block, -1,
                     fmt::format("truncated: expected a 4-byte record marker at byte {}, the file "
                                 "ends at byte {}",
                                 offset, f.size()));
  unsigned char m[4];
  f.read(offset, m, 4, block);
  const std::uint32_t len = load<std::uint32_t>(m, swap);
  if (offset + 8 + len > f.size())
    throw InputError(f.path(), block, -1,
                     fmt::format("truncated: the record at byte {} holds {} bytes but the file "
                                 "ends at byte {}, {} bytes short",
                                 offset, len, f.size(), offset + 8 + len - f.size()));
  f.read(offset + 4 + len, m, 4, block);
  const std::uint32_t trail = load<std::uint32_t>(m, swap);
  if (trail != len)
    throw InputError(f.path(), block, -1,
                     fmt::format("bad record marker: the record at byte {} starts with length {} "
                                 "but ends with {}",
                                 offset, len, trail));
  return {offset + 4, len};
}

bool needs_mass_block(const Header& h) {
  for (int t = 0; t < kTypes; ++t)
    if (h.npart[t] > 0 && h.massarr[t] == 0) return true;
  return false;
}

// Format-1 blocks carry no labels; their names follow from the header (GADGET-2 io.c order).
std::vector<std::string> format1_names(const Header& h) {
  std::vector<std::string> names = {"POS", "VEL", "ID"};
  if (needs_mass_block(h)) names.push_back("MASS");
  if (h.npart[0] > 0) names.insert(names.end(), {"U", "RHO", "HSML"});
  return names;
}

std::string trim_label(const char* label) {
  std::string s(label, 4);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\0')) s.pop_back();
  return s;
}

// Sets the rows, components and element size of `b`; throws if a known block has the wrong size.
// Unknown format-2 blocks are matched against the candidate shapes trying `preferred_size` (the
// float size of POS) first, since a record length alone can be ambiguous (gas x 3 x 4 bytes equals
// 6 rows x 8 bytes when a file holds as many other particles as gas).
void classify(const Part& part, Block& b, int preferred_size) {
  const Header& h = part.header;
  std::array<std::int64_t, kTypes> all{}, gas{}, mass{};
  std::uint64_t n_all = 0, n_mass = 0;
  for (int t = 0; t < kTypes; ++t) {
    all[t] = static_cast<std::int64_t>(n_all);
    n_all += h.npart[t];
    gas[t] = t == 0 ? 0 : -1;
    const bool in_mass = h.npart[t] > 0 && h.massarr[t] == 0;
    mass[t] = in_mass ? static_cast<std::int64_t>(n_mass) : -1;
    if (in_mass) n_mass += h.npart[t];
  }
  struct Kind {
    const std::array<std::int64_t, kTypes>* rows_of;
    std::uint64_t rows;
    int components;
  };
  const Kind k_all1{&all, n_all, 1}, k_all3{&all, n_all, 3}, k_gas1{&gas, h.npart[0], 1},
      k_gas3{&gas, h.npart[0], 3}, k_mass{&mass, n_mass, 1};
  std::vector<Kind> candidates;
  const std::string& n = b.name;
  if (n == "POS" || n == "VEL" || n == "ACCE")
    candidates = {k_all3};
  else if (n == "ID" || n == "POT" || n == "TSTP")
    candidates = {k_all1};
  else if (n == "MASS")
    candidates = {k_mass};
  else if (n == "U" || n == "RHO" || n == "HSML" || n == "NE" || n == "NH" || n == "SFR")
    candidates = {k_gas1};
  else if (part.format == 2)
    candidates = {k_all1, k_all3, k_gas1, k_gas3};
  else
    return;  // an unnamed extra format-1 block: cannot be interpreted, left unused

  for (const int es : {preferred_size, 12 - preferred_size}) {
    for (const Kind& k : candidates) {
      if (b.bytes != k.rows * static_cast<std::uint64_t>(k.components * es)) continue;
      b.usable = true;
      b.components = k.components;
      b.elem_size = es;
      b.integer = n == "ID";
      b.first_row = *k.rows_of;
      return;
    }
  }
  if (candidates.size() == 1)
    throw InputError(part.path, n, -1,
                     fmt::format("record holds {} bytes; expected {} rows x {} x 4 or 8 bytes",
                                 b.bytes, candidates[0].rows, candidates[0].components));
}

// Reads the record structure of one part file (format, byte order, header, blocks).
Part scan(const std::string& path) {
  const InputFile f(path);
  Part part;
  part.path = path;
  unsigned char m[4];
  f.read(0, m, 4, "HEAD");
  const std::uint32_t first = load<std::uint32_t>(m, false);
  if (first == kHeaderBytes || first == 8) {
    part.swap = false;
  } else if (__builtin_bswap32(first) == kHeaderBytes || __builtin_bswap32(first) == 8) {
    part.swap = true;
  } else {
    throw InputError(path, "HEAD", -1,
                     fmt::format("first record marker is {}; expected 256 (format 1) or 8 "
                                 "(format 2) in either byte order",
                                 first));
  }
  part.format = load<std::uint32_t>(m, part.swap) == 8 ? 2 : 1;

  std::uint64_t off = 0;
  std::vector<std::string> names;  // format 1, once the header is known
  for (std::size_t index = 0; off < f.size(); ++index) {
    std::string name;
    if (part.format == 2) {
      const std::string what = index == 0 ? "HEAD" : "label after " + part.last_block;
      const auto [label_off, label_len] = record(f, part.swap, off, what);
      if (label_len != 8)
        throw InputError(path, what, -1,
                         fmt::format("expected an 8-byte label record at byte {}, found {} bytes",
                                     off, label_len));
      char label[4];
      f.read(label_off, label, 4, what);
      name = trim_label(label);
      off = label_off + label_len + 4;
    } else {
      name = index == 0                 ? "HEAD"
             : index - 1 < names.size() ? names[index - 1]
                                        : fmt::format("block {}", index);
    }
    const auto [data_off, len] = record(f, part.swap, off, name);
    off = data_off + len + 4;
    part.last_block = name;
    if (index == 0) {
      if (name != "HEAD" || len != kHeaderBytes)
        throw InputError(
            path, "HEAD", -1,
            fmt::format("expected the 256-byte header first, found {} ({} bytes)", name, len));
      unsigned char header[kHeaderBytes];
      f.read(data_off, header, kHeaderBytes, "HEAD");
      part.header = parse_header(header, part.swap);
      names = format1_names(part.header);
      continue;
    }
    Block b;
    b.name = name;
    b.offset = data_off;
    b.bytes = len;
    part.blocks.push_back(b);
  }
  for (Block& b : part.blocks)
    if (b.name == "POS") classify(part, b, 4);
  const Block* pos = part.find("POS");
  const int float_size = pos && pos->usable ? pos->elem_size : 4;
  for (Block& b : part.blocks)
    if (b.name != "POS") classify(part, b, float_size);
  return part;
}

// An extra block to read, and which batch field each component goes to.
struct FieldRead {
  std::string block;
  std::array<std::string, 3> targets;  // batch field per component; empty: not wanted
};

const char* const kAxes[3] = {"x", "y", "z"};

class GadgetBinaryReader final : public SnapshotReader {
 public:
  GadgetBinaryReader(const std::vector<std::string>& paths, const ReadOptions& options);
  const SnapshotInfo& info() const override { return info_; }
  ParticleBatch read(std::uint64_t first, std::uint64_t n) override;

 private:
  void select_fields(const Part& ref, const ReadOptions& options);
  void check_part(const Part& part) const;
  const InputFile& part_file(std::size_t part);
  void read_rows(std::size_t part, const std::string& block, std::uint64_t first,
                 std::uint64_t count, double* out);
  void read_span(const PartSpan& span, ParticleBatch& b);

  int type_;
  SnapshotInfo info_;
  std::vector<Part> parts_;
  std::vector<std::uint64_t> counts_;
  bool density_ = false;
  std::vector<FieldRead> fields_;
  ColumnLabels labels_;
  std::vector<unsigned char> bytes_;
  std::vector<double> scratch_;
  std::size_t open_part_ = SIZE_MAX;
  std::unique_ptr<InputFile> open_file_;
};

GadgetBinaryReader::GadgetBinaryReader(const std::vector<std::string>& paths,
                                       const ReadOptions& options)
    : type_(options.particle_type) {
  if (type_ < 0 || type_ >= kTypes)
    throw InputError(paths.front(), "", -1,
                     fmt::format("particle type {} asked for; GADGET has types 0-5", type_));
  parts_.push_back(scan(paths.front()));
  const Header h0 = parts_.front().header;  // a copy: parts_ grows below
  info_.files = snapshot_part_paths(
      paths, static_cast<std::uint64_t>(std::max<std::int64_t>(h0.num_files, 1)),
      "header num_files");
  for (std::size_t i = 1; i < info_.files.size(); ++i) parts_.push_back(scan(info_.files[i]));
  info_.format = parts_.front().format == 2 ? "gadget2" : "gadget1";
  info_.hsml_convention = "GADGET HSML is the kernel support radius H; h = H/2";
  info_.box_size = h0.box_size;
  info_.time = h0.time;
  info_.redshift = h0.redshift;

  // npartTotal (+ HighWord << 32) must equal the sum of npart over the parts. Single-file
  // snapshots whose writer left npartTotal all zero are accepted.
  const bool totals_unset =
      info_.files.size() == 1 &&
      std::all_of(h0.total.begin(), h0.total.end(), [](std::uint64_t t) { return t == 0; });
  for (int t = 0; t < kTypes && !totals_unset; ++t) {
    std::vector<std::uint64_t> per_file;
    for (const Part& p : parts_) per_file.push_back(p.header.npart[t]);
    check_total_count(info_.files, per_file, h0.total[t], fmt::format("header npartTotal[{}]", t),
                      fmt::format("npart[{}]", t));
  }
  for (const Part& p : parts_) counts_.push_back(p.header.npart[type_]);
  for (const std::uint64_t c : counts_) info_.count += c;

  std::size_t ref = 0;  // the first part holding particles of the type
  while (ref + 1 < parts_.size() && parts_[ref].header.npart[type_] == 0) ++ref;
  if (counts_[ref] > 0) {
    const Block* rho = parts_[ref].find("RHO");
    density_ = rho && rho->usable && rho->first_row[type_] >= 0;
    select_fields(parts_[ref], options);
  }
  for (const Part& p : parts_)
    if (p.header.npart[type_] > 0) check_part(p);

  labels_.position = "POS";
  labels_.h = "HSML";
  labels_.density = "RHO";
  for (const FieldRead& fr : fields_)
    for (const std::string& t : fr.targets)
      if (!t.empty()) labels_.fields[t] = fr.block;
}

void GadgetBinaryReader::select_fields(const Part& ref, const ReadOptions& options) {
  const std::vector<std::string> core = {
      "POS", "HSML", "MASS", "RHO", "Coordinates", "SmoothingLength", "Masses", "Density"};
  auto is_core = [&](const std::string& n) {
    return std::find(core.begin(), core.end(), n) != core.end();
  };
  std::vector<const Block*> available;
  for (const Block& b : ref.blocks) {
    if (!b.usable || b.first_row[type_] < 0 || is_core(b.name)) continue;
    available.push_back(&b);
    if (b.components == 1) {
      info_.available_fields.push_back(b.name);
    } else {
      for (const char* axis : kAxes) info_.available_fields.push_back(b.name + "." + axis);
    }
  }
  auto find = [&](const std::string& name) -> const Block* {
    for (const Block* b : available)
      if (b->name == name) return b;
    return nullptr;
  };
  auto want = [&](const Block& b, int component) {
    auto it = std::find_if(fields_.begin(), fields_.end(),
                           [&](const FieldRead& f) { return f.block == b.name; });
    if (it == fields_.end()) it = fields_.insert(fields_.end(), FieldRead{b.name, {}});
    if (b.components == 1) {
      it->targets[0] = b.name;
      return;
    }
    for (int c = 0; c < 3; ++c)
      if (component < 0 || component == c) it->targets[c] = b.name + "." + kAxes[c];
  };
  for (const std::string& name : options.fields) {
    if (name == "*") {
      for (const Block* b : available) want(*b, -1);
    } else if (const Block* b = find(name)) {
      want(*b, -1);
    } else if (!is_core(name)) {
      const auto dot = name.rfind('.');
      const Block* base = dot == std::string::npos ? nullptr : find(name.substr(0, dot));
      const std::string axis = dot == std::string::npos ? "" : name.substr(dot + 1);
      const int c = axis == "x" ? 0 : axis == "y" ? 1 : axis == "z" ? 2 : -1;
      if (!base || base->components != 3 || c < 0) {
        std::string list;
        for (const std::string& a : info_.available_fields) list += (list.empty() ? "" : " ") + a;
        throw InputError(ref.path, name, -1, "requested block not found; available: " + list);
      }
      want(*base, c);
    }
  }
}

void GadgetBinaryReader::check_part(const Part& part) const {
  auto require = [&](const std::string& name, const std::string& why) {
    const Block* b = part.find(name);
    if (b && b->usable && b->first_row[type_] >= 0) return;
    if (b && b->usable)
      throw InputError(part.path, name, -1,
                       fmt::format("holds no particles of type {} ({})", type_, why));
    throw InputError(part.path, name, -1,
                     fmt::format("required block missing ({}; the file ends after block {})", why,
                                 part.last_block));
  };
  require("POS", "positions");
  require("HSML", "smoothing lengths, gas only in GADGET");
  const double m = part.header.massarr[type_];
  if (m == 0) {
    require("MASS", fmt::format("header massarr[{}] is 0", type_));
  } else if (!std::isfinite(m) || m < 0) {
    throw InputError(part.path, fmt::format("header massarr[{}]", type_), -1,
                     fmt::format("is {}; a mass must be > 0", m));
  }
  if (density_) require("RHO", "densities, present in the first part");
  for (const FieldRead& fr : fields_) require(fr.block, "requested field");
}

const InputFile& GadgetBinaryReader::part_file(std::size_t part) {
  if (open_part_ != part) {
    open_file_ = std::make_unique<InputFile>(parts_[part].path);
    open_part_ = part;
  }
  return *open_file_;
}

// Rows [first, first + count) of the selected type in `block` as doubles (components interleaved).
void GadgetBinaryReader::read_rows(std::size_t part, const std::string& block, std::uint64_t first,
                                   std::uint64_t count, double* out) {
  const Part& p = parts_[part];
  const Block& b = *p.find(block);
  const std::size_t values = count * static_cast<std::size_t>(b.components);
  const std::uint64_t row_bytes = static_cast<std::uint64_t>(b.components * b.elem_size);
  bytes_.resize(values * static_cast<std::size_t>(b.elem_size));
  part_file(part).read(
      b.offset + (static_cast<std::uint64_t>(b.first_row[type_]) + first) * row_bytes,
      bytes_.data(), bytes_.size(), block);
  const unsigned char* src = bytes_.data();
  const bool swap = p.swap;
  if (b.elem_size == 4 && b.integer) {
    for (std::size_t i = 0; i < values; ++i) out[i] = load<std::uint32_t>(src + 4 * i, swap);
  } else if (b.elem_size == 4) {
    for (std::size_t i = 0; i < values; ++i)
      out[i] = std::bit_cast<float>(load<std::uint32_t>(src + 4 * i, swap));
  } else if (b.integer) {
    for (std::size_t i = 0; i < values; ++i)
      out[i] = static_cast<double>(load<std::uint64_t>(src + 8 * i, swap));
  } else {
    for (std::size_t i = 0; i < values; ++i) out[i] = load_f64(src + 8 * i, swap);
  }
}

void GadgetBinaryReader::read_span(const PartSpan& s, ParticleBatch& b) {
  const std::size_t o = s.out_offset, n = s.count;
  scratch_.resize(3 * n);
  read_rows(s.part, "POS", s.first, n, scratch_.data());
  for (std::size_t i = 0; i < n; ++i) {
    b.x[o + i] = scratch_[3 * i];
    b.y[o + i] = scratch_[3 * i + 1];
    b.z[o + i] = scratch_[3 * i + 2];
  }
  read_rows(s.part, "HSML", s.first, n, b.h.data() + o);
  for (std::size_t i = 0; i < n; ++i) b.h[o + i] *= 0.5;  // support radius H -> h = H/2
  const double m = parts_[s.part].header.massarr[type_];
  if (m > 0) {
    std::fill_n(b.mass.begin() + o, n, m);
  } else {
    read_rows(s.part, "MASS", s.first, n, b.mass.data() + o);
  }
  if (density_) read_rows(s.part, "RHO", s.first, n, b.density.data() + o);
  for (const FieldRead& fr : fields_) {
    const Block& blk = *parts_[s.part].find(fr.block);
    if (blk.components == 1) {
      read_rows(s.part, fr.block, s.first, n, b.fields[fr.targets[0]].data() + o);
      continue;
    }
    read_rows(s.part, fr.block, s.first, n, scratch_.data());
    for (int c = 0; c < 3; ++c) {
      if (fr.targets[c].empty()) continue;
      double* dst = b.fields[fr.targets[c]].data() + o;
      for (std::size_t i = 0; i < n; ++i) dst[i] = scratch_[3 * i + c];
    }
  }
}

ParticleBatch GadgetBinaryReader::read(std::uint64_t first, std::uint64_t n) {
  const std::vector<PartSpan> spans = split_range(counts_, first, n);
  ParticleBatch b;
  for (const FieldRead& fr : fields_)
    for (const std::string& t : fr.targets)
      if (!t.empty()) b.fields[t];
  if (density_) b.density.resize(n);
  b.resize(n);
  for (const PartSpan& s : spans) {
    read_span(s, b);
    labels_.mass = parts_[s.part].header.massarr[type_] > 0
                       ? fmt::format("header massarr[{}]", type_)
                       : "MASS";
    validate_particles(b, s.out_offset, s.count, parts_[s.part].path, s.first, labels_);
  }
  return b;
}

}  // namespace

std::unique_ptr<SnapshotReader> open_gadget_binary_snapshot(const std::vector<std::string>& paths,
                                                            const ReadOptions& options) {
  return std::make_unique<GadgetBinaryReader>(paths, options);
}

}  // namespace sphstream::formats
