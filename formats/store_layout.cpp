// Byte-level encoding of the store's preamble and node records, and the JSON header. The host is
// little-endian (static_assert below), so fields are copied with memcpy at fixed offsets.
#include "formats/store_layout.h"

#include <bit>
#include <cstring>
#include <nlohmann/json.hpp>

#include "formats/input_error.h"
#include "formats/store_checksum.h"

namespace sphstream::formats {
static_assert(std::endian::native == std::endian::little, "the store is little-endian");

namespace {

template <typename T>
void put(unsigned char* out, std::size_t at, T v) {
  std::memcpy(out + at, &v, sizeof(T));
}
template <typename T>
T get(const unsigned char* in, std::size_t at) {
  T v;
  std::memcpy(&v, in + at, sizeof(T));
  return v;
}

}  // namespace

void encode_preamble(const Preamble& p, unsigned char out[kPreambleSize]) {
  std::memset(out, 0, kPreambleSize);
  std::memcpy(out, kStoreMagic, 8);
  put(out, 8, p.version);
  put(out, 12, p.column_count);
  put(out, 16, p.header_offset);
  put(out, 24, p.header_size);
  put(out, 32, p.header_xxh64);
  put(out, 40, p.table_offset);
  put(out, 48, p.table_size);
  put(out, 56, p.table_xxh64);
  put(out, 64, p.node_count);
  put(out, 72, p.file_size);
  put(out, 80, p.record_size);
  put(out, 88, xxh64(out, 88));
}

Preamble decode_preamble(const unsigned char in[kPreambleSize], const std::string& path) {
  if (std::memcmp(in, kStoreMagic, 8) != 0)
    throw InputError(path, "", -1, "not a sphstream LOD store (no SPHSTORE magic)");
  Preamble p;
  p.version = get<std::uint32_t>(in, 8);
  if (p.version != kStoreVersion)
    throw InputError(path, "preamble.version", -1,
                     "store format version " + std::to_string(p.version) +
                         " is not supported (this build reads version " +
                         std::to_string(kStoreVersion) + ")");
  if (get<std::uint64_t>(in, 88) != xxh64(in, 88))
    throw InputError(path, "preamble", -1, "checksum mismatch (corrupt store)");
  p.column_count = get<std::uint32_t>(in, 12);
  p.header_offset = get<std::uint64_t>(in, 16);
  p.header_size = get<std::uint64_t>(in, 24);
  p.header_xxh64 = get<std::uint64_t>(in, 32);
  p.table_offset = get<std::uint64_t>(in, 40);
  p.table_size = get<std::uint64_t>(in, 48);
  p.table_xxh64 = get<std::uint64_t>(in, 56);
  p.node_count = get<std::uint64_t>(in, 64);
  p.file_size = get<std::uint64_t>(in, 72);
  p.record_size = get<std::uint32_t>(in, 80);
  return p;
}

void encode_node_record(const NodeRecord& r, std::size_t columns, unsigned char* out) {
  std::memset(out, 0, node_record_size(columns));
  for (int a = 0; a < 3; ++a) {
    put(out, 8 * a, r.lo[a]);
    put(out, 24 + 8 * a, r.hi[a]);
  }
  put(out, 48, r.level);
  put(out, 52, r.parent);
  put(out, 56, r.first_child);
  put(out, 60, r.child_mask);
  put(out, 61, r.flags);
  put(out, 64, r.count);
  put(out, 72, r.subtree_count);
  put(out, 80, r.scale);
  put(out, 88, r.mass);
  put(out, 96, r.displacement);
  for (std::size_t c = 0; c < columns; ++c) {
    const ColumnRef& ref = r.columns.at(c);
    const std::size_t at = 104 + 40 * c;
    put(out, at, ref.offset);
    put(out, at + 8, ref.size);
    put(out, at + 16, ref.xxh64);
    put(out, at + 24, ref.raw_size);
    put(out, at + 32, static_cast<std::uint32_t>(ref.encoding));
    put(out, at + 36, ref.bits);
  }
  for (std::size_t k = 0; k < columns + 2; ++k) {
    const std::size_t at = 104 + 40 * columns + 16 * k;
    put(out, at, r.ranges.at(k).min);
    put(out, at + 8, r.ranges.at(k).max);
  }
}

NodeRecord decode_node_record(const unsigned char* in, std::size_t columns) {
  NodeRecord r;
  for (int a = 0; a < 3; ++a) {
    r.lo[a] = get<double>(in, 8 * a);
    r.hi[a] = get<double>(in, 24 + 8 * a);
  }
  r.level = get<std::uint32_t>(in, 48);
  r.parent = get<std::uint32_t>(in, 52);
  r.first_child = get<std::uint32_t>(in, 56);
  r.child_mask = get<std::uint8_t>(in, 60);
  r.flags = get<std::uint8_t>(in, 61);
  r.count = get<std::uint64_t>(in, 64);
  r.subtree_count = get<std::uint64_t>(in, 72);
  r.scale = get<double>(in, 80);
  r.mass = get<double>(in, 88);
  r.displacement = get<double>(in, 96);
  r.columns.resize(columns);
  for (std::size_t c = 0; c < columns; ++c) {
    const std::size_t at = 104 + 40 * c;
    r.columns[c] = {get<std::uint64_t>(in, at),
                    get<std::uint64_t>(in, at + 8),
                    get<std::uint64_t>(in, at + 16),
                    get<std::uint64_t>(in, at + 24),
                    static_cast<ColumnEncoding>(get<std::uint32_t>(in, at + 32)),
                    get<std::uint32_t>(in, at + 36)};
  }
  r.ranges.resize(columns + 2);
  for (std::size_t k = 0; k < columns + 2; ++k) {
    const std::size_t at = 104 + 40 * columns + 16 * k;
    r.ranges[k] = {get<double>(in, at), get<double>(in, at + 8)};
  }
  return r;
}

std::string header_to_json(const StoreHeader& h) {
  nlohmann::ordered_json j;
  j["format"] = "sphstream-lod-store";
  j["version"] = h.version;
  j["root_bounds"] = {{"lo", h.root_lo}, {"hi", h.root_hi}};
  j["data_bounds"] = {{"lo", h.data_lo}, {"hi", h.data_hi}};
  j["box_size"] = h.box_size;
  j["particle_count"] = h.particle_count;
  j["total_mass"] = h.total_mass;
  j["kernel"] = h.kernel;
  j["kernel_variance"] = h.kernel_variance;
  j["smoothing_length"] = h.smoothing_length;
  auto& cols = j["columns"] = nlohmann::ordered_json::array();
  for (const auto& c : h.columns)
    cols.push_back(
        {{"name", c.name}, {"components", c.components}, {"type", c.type}, {"units", c.units}});
  j["lod"] = {{"leaf_capacity", h.leaf_capacity},
              {"merge_grid", h.merge_grid},
              {"depth", h.depth},
              {"node_count", h.node_count}};
  const Provenance& p = h.provenance;
  j["provenance"] = {{"inputs", p.inputs},
                     {"input_format", p.input_format},
                     {"hsml_convention", p.hsml_convention},
                     {"command", p.command},
                     {"created", p.created},
                     {"software", p.software}};
  return j.dump(2);
}

StoreHeader header_from_json(const std::string& text, const std::string& path) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const std::exception& e) {
    throw InputError(path, "header", -1, std::string("not valid JSON: ") + e.what());
  }
  std::string key;
  try {
    StoreHeader h;
    auto at = [&](const char* k) -> const nlohmann::json& {
      key = k;
      return j.at(k);
    };
    if (at("format").get<std::string>() != "sphstream-lod-store")
      throw InputError(path, "header.format", -1, "not a sphstream LOD store header");
    h.version = at("version").get<std::uint32_t>();
    h.root_lo = at("root_bounds").at("lo").get<std::array<double, 3>>();
    h.root_hi = at("root_bounds").at("hi").get<std::array<double, 3>>();
    h.data_lo = at("data_bounds").at("lo").get<std::array<double, 3>>();
    h.data_hi = at("data_bounds").at("hi").get<std::array<double, 3>>();
    // Optional (absent in stores written before it existed): 0 = not periodic.
    key = "box_size";
    h.box_size = j.value("box_size", 0.0);
    h.particle_count = at("particle_count").get<std::uint64_t>();
    h.total_mass = at("total_mass").get<double>();
    h.kernel = at("kernel").get<std::string>();
    h.kernel_variance = at("kernel_variance").get<double>();
    h.smoothing_length = at("smoothing_length").get<std::string>();
    for (const auto& c : at("columns"))
      h.columns.push_back({c.at("name").get<std::string>(), c.at("components").get<int>(),
                           c.at("type").get<std::string>(), c.at("units").get<std::string>()});
    const auto& lod = at("lod");
    h.leaf_capacity = lod.at("leaf_capacity").get<std::uint32_t>();
    h.merge_grid = lod.at("merge_grid").get<std::uint32_t>();
    h.depth = lod.at("depth").get<std::uint32_t>();
    h.node_count = lod.at("node_count").get<std::uint64_t>();
    const auto& p = at("provenance");
    h.provenance = {p.at("inputs").get<std::vector<std::string>>(),
                    p.at("input_format").get<std::string>(),
                    p.at("hsml_convention").get<std::string>(),
                    p.at("command").get<std::string>(),
                    p.at("created").get<std::string>(),
                    p.at("software").get<std::string>()};
    if (h.columns.empty() || h.columns[0].name != "position" || h.columns[0].components != 3)
      throw InputError(path, "header.columns", 0, "column 0 must be the 3-component position");
    return h;
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path, "header." + key, -1, std::string("missing or mistyped: ") + e.what());
  }
}

}  // namespace sphstream::formats
