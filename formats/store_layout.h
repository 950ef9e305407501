// The LOD store's layout (formats/STORE_FORMAT.md is the normative description): the fixed
// preamble, the JSON header's contents as a struct, and the fixed-size binary node records.
// Everything on disk is little-endian; offsets are bytes from the start of the file.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace sphstream::formats {

inline constexpr char kStoreMagic[8] = {'S', 'P', 'H', 'S', 'T', 'O', 'R', 'E'};
inline constexpr std::uint32_t kStoreVersion = 1;
inline constexpr std::size_t kPreambleSize = 96;
inline constexpr std::uint32_t kNoNode = 0xFFFFFFFFu;
// Positions are stored quantised only if the quantisation error is at most this fraction of the
// smallest h in the node (otherwise as float64).
inline constexpr double kPositionErrorPerH = 1e-3;

// Per node and column, how the frame's decompressed bytes encode the values (STORE_FORMAT.md).
enum class ColumnEncoding : std::uint32_t {
  F32 = 1,  // float32 values, byte-shuffled
  F64 = 2,  // float64 values, byte-shuffled (exact)
  Q32 = 3,  // positions only: uint32 per component, k-bit steps over the node's position ranges
};

struct Preamble {
  std::uint32_t version = kStoreVersion;
  std::uint64_t header_offset = 0, header_size = 0, header_xxh64 = 0;
  std::uint64_t table_offset = 0, table_size = 0, table_xxh64 = 0;
  std::uint64_t node_count = 0;
  std::uint64_t file_size = 0;
  std::uint32_t column_count = 0, record_size = 0;
};

// One attribute column. Column 0 is always "position" (3 components, x y z); the others are
// scalars named as in ParticleBatch::column(): "SmoothingLength" (h, support 2h), "Masses",
// "Density", then extra fields.
struct ColumnSchema {
  std::string name;
  int components = 1;
  std::string type;   // "float64x3" for position, "float" otherwise (f32 or f64 per frame)
  std::string units;  // "input length unit" etc., or "unknown"
};

struct Provenance {
  std::vector<std::string> inputs;
  std::string input_format;
  std::string hsml_convention;  // as the reader reported it
  std::string command;
  std::string created;  // ISO 8601 UTC
  std::string software;
};

struct StoreHeader {
  std::uint32_t version = kStoreVersion;
  std::array<double, 3> root_lo{}, root_hi{};  // the root cube: octree node bounds derive from it
  std::array<double, 3> data_lo{}, data_hi{};  // tight bounds of the particle positions
  double box_size = 0.0;  // side of the input's periodic box [0, L)^3; 0 when not periodic
  std::uint64_t particle_count = 0;
  double total_mass = 0.0;
  std::string kernel = "m4";  // "m4" | "wendland2"
  double kernel_variance = 0.9;
  std::string smoothing_length = "h; kernel support radius 2h";
  std::vector<ColumnSchema> columns;
  std::uint32_t leaf_capacity = 0, merge_grid = 0, depth = 0;
  std::uint64_t node_count = 0;
  Provenance provenance;
};

struct ColumnRef {
  std::uint64_t offset = 0, size = 0;  // the zstd frame: bytes [offset, offset + size)
  std::uint64_t xxh64 = 0;             // of the compressed frame bytes
  std::uint64_t raw_size = 0;          // decompressed bytes
  ColumnEncoding encoding = ColumnEncoding::F64;
  std::uint32_t bits = 0;  // Q32: quantisation bits k (values < 2^k); 0 for other encodings
  bool operator==(const ColumnRef&) const = default;
};

struct ValueRange {
  double min = 0.0, max = 0.0;
  bool operator==(const ValueRange&) const = default;
};

struct NodeRecord {
  std::array<double, 3> lo{}, hi{};  // octree cell (a cube), from the root cube and the level
  std::uint32_t level = 0;
  std::uint32_t parent = kNoNode;
  std::uint32_t first_child = kNoNode;  // children are consecutive records, in octant order
  std::uint8_t child_mask = 0;          // bit o set: octant o (x + 2y + 4z) exists
  std::uint8_t flags = 0;               // bit 0: leaf (holds original particles)
  std::uint64_t count = 0;              // particles stored in this node
  std::uint64_t subtree_count = 0;      // original particles in the subtree
  double scale = 0.0;         // representative smoothing length the LOD cut compares against
  double mass = 0.0;          // Σ m of the stored particles (= the subtree's mass)
  double displacement = 0.0;  // LOD error: mass-weighted RMS distance of the subtree's originals
                              // from their representative (0 for leaves)
  std::vector<ColumnRef> columns;  // one per schema column
  std::vector<ValueRange> ranges;  // x, y, z, then one per further column

  bool leaf() const { return flags & 1u; }
  int child_count() const { return __builtin_popcount(child_mask); }
  bool operator==(const NodeRecord&) const = default;
};

// Bytes of one node record for a schema of `columns` columns (column 0 = position).
constexpr std::size_t node_record_size(std::size_t columns) {
  return 104 + 40 * columns + 16 * (columns + 2);
}

void encode_preamble(const Preamble& p, unsigned char out[kPreambleSize]);
// Throws InputError (naming `path`) for a foreign file, an unknown version or a bad checksum.
Preamble decode_preamble(const unsigned char in[kPreambleSize], const std::string& path);

void encode_node_record(const NodeRecord& r, std::size_t columns, unsigned char* out);
NodeRecord decode_node_record(const unsigned char* in, std::size_t columns);

std::string header_to_json(const StoreHeader& h);
// Throws InputError naming `path` and the missing or bad key.
StoreHeader header_from_json(const std::string& text, const std::string& path);

}  // namespace sphstream::formats
