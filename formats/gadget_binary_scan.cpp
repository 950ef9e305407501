#include "formats/gadget_binary_scan.h"

#include <algorithm>

namespace sphstream::formats::gadget_binary {
namespace {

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

}  // namespace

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

}  // namespace sphstream::formats::gadget_binary
