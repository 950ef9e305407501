// GADGET binary snapshot reader (formats 1 and 2), see gadget_binary_reader.h. open() scans every
// part's record structure (markers checked, nothing but the header read), classifies each block
// (rows per particle type, components, element size from the record length) and checks that the
// blocks the selected type needs are there; read(first, n) then preads the wanted rows of each
// block and converts them to double, and map() maps POS, HSML and MASS where they lie.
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
#include <memory>
#include <optional>

#include "formats/file_mapping.h"
#include "formats/gadget_binary_scan.h"
#include "formats/input_error.h"
#include "formats/particle_columns.h"
#include "formats/validate.h"

namespace sphstream::formats {

namespace {

using namespace gadget_binary;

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
  std::optional<Mapped> map() override;

 private:
  // The selected type's rows of `block` in part `part` as mapped columns (one per component)
  // times `scale`, or nullopt where the file does not store them as floats of our byte order.
  struct MappedBlock {
    std::shared_ptr<const FileMapping> mapping;
    std::array<ColumnView, 3> columns;
  };
  std::optional<MappedBlock> map_block(std::size_t part, const std::string& block, int components,
                                       double scale) const;
  std::string mass_label(std::size_t part) const;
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
  check_box_size(paths.front(), "header BoxSize", h0.box_size);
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
    density_ = options.density && rho && rho->usable && rho->first_row[type_] >= 0;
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
    labels_.mass = mass_label(s.part);
    validate_particles(b, s.out_offset, s.count, parts_[s.part].path, s.first, labels_);
  }
  return b;
}

std::string GadgetBinaryReader::mass_label(std::size_t part) const {
  return parts_[part].header.massarr[type_] > 0 ? fmt::format("header massarr[{}]", type_) : "MASS";
}

std::optional<GadgetBinaryReader::MappedBlock> GadgetBinaryReader::map_block(
    std::size_t part, const std::string& block, int components, double scale) const {
  const Part& p = parts_[part];
  const Block* b = p.find(block);
  if (p.swap || !b || !b->usable || b->integer || b->components != components ||
      b->first_row[type_] < 0)
    return std::nullopt;
  const std::uint64_t row = std::uint64_t(components) * std::uint64_t(b->elem_size);
  MappedBlock out;
  out.mapping = std::make_shared<const FileMapping>(
      p.path, b->offset + std::uint64_t(b->first_row[type_]) * row, counts_[part] * row);
  for (int c = 0; c < components; ++c) {
    const unsigned char* at = out.mapping->data() + std::size_t(b->elem_size) * std::size_t(c);
    out.columns[c] = b->elem_size == 4
                         ? ColumnView::of(reinterpret_cast<const float*>(at), row, scale)
                         : ColumnView::of(reinterpret_cast<const double*>(at), row, scale);
  }
  return out;
}

// The blocks are raw arrays of the file's floats, so a snapshot of our byte order maps as it is
// (scan() has checked the record markers and the blocks' lengths); one of the other byte order
// is read and swapped.
std::optional<SnapshotReader::Mapped> GadgetBinaryReader::map() {
  Mapped out;
  auto mappings = std::make_shared<std::vector<std::shared_ptr<const FileMapping>>>();
  for (std::size_t p = 0; p < parts_.size(); ++p) {
    ParticleColumns c;
    c.count = counts_[p];
    if (c.count > 0) {
      const double m = parts_[p].header.massarr[type_];
      const auto pos = map_block(p, "POS", 3, 1.0);
      const auto h = pos ? map_block(p, "HSML", 1, 0.5) : std::nullopt;  // H -> h = H/2
      const auto mass = h && m == 0 ? map_block(p, "MASS", 1, 1.0) : std::nullopt;
      if (!pos || !h || (m == 0 && !mass)) return std::nullopt;
      c.x = pos->columns[0], c.y = pos->columns[1], c.z = pos->columns[2];
      c.h = h->columns[0];
      c.mass = mass ? mass->columns[0] : ColumnView::constant(m);
      for (const auto* b : {&*pos, &*h}) mappings->push_back(b->mapping);
      if (mass) mappings->push_back(mass->mapping);
      ColumnLabels labels = labels_;
      labels.mass = mass_label(p);
      validate_columns(c, parts_[p].path, labels);
    }
    out.parts.push_back(c);
  }
  out.mapping = std::move(mappings);
  return out;
}

}  // namespace

std::unique_ptr<SnapshotReader> open_gadget_binary_snapshot(const std::vector<std::string>& paths,
                                                            const ReadOptions& options) {
  return std::make_unique<GadgetBinaryReader>(paths, options);
}

}  // namespace sphstream::formats
