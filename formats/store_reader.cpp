// StoreReader and verify_store: opening checks (magic, version, checksums, size) and the full
// per-node verification.
#include "formats/store_reader.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "formats/input_error.h"
#include "formats/store_checksum.h"
#include "formats/store_codec.h"
#include "formats/store_validate.h"

namespace sphstream::formats {
namespace {

void read_all(int fd, void* data, std::size_t size, std::uint64_t offset, const std::string& path) {
  auto* p = static_cast<unsigned char*>(data);
  while (size > 0) {
    const ssize_t got = ::pread(fd, p, size, static_cast<off_t>(offset));
    if (got < 0 && errno == EINTR) continue;
    if (got <= 0)
      throw InputError(path, "", -1,
                       got == 0 ? std::string("unexpected end of file (truncated store)")
                                : std::string("read failed: ") + std::strerror(errno));
    p += got;
    size -= static_cast<std::size_t>(got);
    offset += static_cast<std::uint64_t>(got);
  }
}

std::size_t element_bytes(ColumnEncoding e) {
  return e == ColumnEncoding::F32 || e == ColumnEncoding::Q32 ? 4 : 8;
}

}  // namespace

StoreReader::StoreReader(const std::string& path) : path_(path) {
  fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd_ < 0) throw InputError(path, "", -1, std::string("cannot open: ") + std::strerror(errno));
  try {
    struct stat st {};
    ::fstat(fd_, &st);
    const auto size = static_cast<std::uint64_t>(st.st_size);
    if (size < kPreambleSize)
      throw InputError(path, "", -1,
                       "too short for a sphstream store (" + std::to_string(size) + " bytes)");
    unsigned char pre[kPreambleSize];
    read_all(fd_, pre, kPreambleSize, 0, path);
    preamble_ = decode_preamble(pre, path);
    if (preamble_.file_size != size)
      throw InputError(path, "", -1,
                       "truncated or extended store: " + std::to_string(size) +
                           " bytes, the preamble says " + std::to_string(preamble_.file_size));
    const Preamble& p = preamble_;
    if (p.header_offset < kPreambleSize || p.header_offset + p.header_size != p.table_offset ||
        p.table_offset + p.table_size != p.file_size ||
        p.record_size != node_record_size(p.column_count) ||
        p.table_size != p.node_count * p.record_size || p.node_count == 0)
      throw InputError(path, "preamble", -1, "inconsistent section offsets or sizes");
    std::string json(p.header_size, '\0');
    read_all(fd_, json.data(), json.size(), p.header_offset, path);
    if (xxh64(json.data(), json.size()) != p.header_xxh64)
      throw InputError(path, "header", -1, "checksum mismatch (corrupt store)");
    header_ = header_from_json(json, path);
    if (header_.version != p.version || header_.columns.size() != p.column_count ||
        header_.node_count != p.node_count)
      throw InputError(path, "header", -1, "disagrees with the preamble");
    std::vector<unsigned char> table(p.table_size);
    read_all(fd_, table.data(), table.size(), p.table_offset, path);
    if (xxh64(table.data(), table.size()) != p.table_xxh64)
      throw InputError(path, "node table", -1, "checksum mismatch (corrupt store)");
    nodes_.reserve(p.node_count);
    for (std::uint64_t i = 0; i < p.node_count; ++i)
      nodes_.push_back(decode_node_record(table.data() + i * p.record_size, p.column_count));
    // The payload lies between the preamble and the header.
    check_node_table(header_, nodes_, p.header_offset, path);
  } catch (...) {
    ::close(fd_);
    fd_ = -1;
    throw;
  }
}

StoreReader::~StoreReader() {
  if (fd_ >= 0) ::close(fd_);
}

int StoreReader::column_index(const std::string& name) const {
  for (std::size_t c = 0; c < header_.columns.size(); ++c)
    if (header_.columns[c].name == name) return static_cast<int>(c);
  return -1;
}

std::vector<unsigned char> StoreReader::read_frame(std::uint32_t node, std::size_t column) const {
  if (node >= nodes_.size()) throw std::out_of_range(path_ + ": no node " + std::to_string(node));
  const ColumnRef& ref = nodes_[node].columns.at(column);
  const std::string& name = header_.columns[column].name;
  // Written so that no sum can wrap (a size of 2^64-1 passed `offset + size > end`).
  if (ref.offset < kPreambleSize || ref.offset > preamble_.header_offset ||
      ref.size > preamble_.header_offset - ref.offset)
    throw InputError(path_, "node", node, "column " + name + ": byte range outside the payload");
  std::vector<unsigned char> frame(ref.size);
  read_all(fd_, frame.data(), frame.size(), ref.offset, path_);
  if (xxh64(frame.data(), frame.size()) != ref.xxh64)
    throw InputError(path_, "node", node, "column " + name + ": checksum mismatch (corrupt frame)");
  return frame;
}

ParticleBatch StoreReader::read_node(std::uint32_t node,
                                     const std::vector<std::string>& columns) const {
  const NodeRecord& rec = nodes_.at(node);
  const std::size_t n = rec.count;
  ParticleBatch out;
  for (std::size_t c = 0; c < header_.columns.size(); ++c) {
    const std::string& name = header_.columns[c].name;
    if (!columns.empty() && std::find(columns.begin(), columns.end(), name) == columns.end())
      continue;
    const std::vector<unsigned char> frame = read_frame(node, c);
    try {
      if (c == 0) {
        out.x.resize(n);
        out.y.resize(n);
        out.z.resize(n);
        decode_positions(frame.data(), frame.size(), rec.columns[0].encoding, rec.columns[0].bits,
                         n, rec.ranges.data(), out.x.data(), out.y.data(), out.z.data());
        continue;
      }
      std::vector<double>* dst = name == "SmoothingLength" ? &out.h
                                 : name == "Masses"        ? &out.mass
                                 : name == "Density"       ? &out.density
                                                           : &out.fields[name];
      dst->resize(n);
      decode_scalars(frame.data(), frame.size(), rec.columns[c].encoding, n, dst->data());
    } catch (const std::runtime_error& e) {
      if (dynamic_cast<const InputError*>(&e)) throw;
      throw InputError(path_, "node", node, "column " + name + ": " + e.what());
    }
  }
  return out;
}

namespace {

// The first structural problem of node i, or "".
std::string check_structure(const StoreReader& store, std::uint32_t i) {
  const auto& nodes = store.nodes();
  const NodeRecord& r = nodes[i];
  const std::size_t columns = store.header().columns.size();
  if (r.columns.size() != columns || r.ranges.size() != columns + 2) return "bad column count";
  if (r.count == 0 || r.count > r.subtree_count) return "particle count 0 or above subtree count";
  if (i == 0 && (r.parent != kNoNode || r.level != 0)) return "root has a parent or level != 0";
  if (i != 0 && (r.parent >= i || nodes[r.parent].level + 1 != r.level))
    return "parent link or level inconsistent";
  const double side = r.hi[0] - r.lo[0];
  // Bounds are computed from the root cube in double: allow their rounding (magnitude-relative)
  // on top of a 1e-9 fraction of the side.
  double mag = 0;
  for (int a = 0; a < 3; ++a) mag = std::max({mag, std::fabs(r.lo[a]), std::fabs(r.hi[a])});
  const double slack = 1e-9 * side + 1e-14 * mag;
  for (int a = 0; a < 3; ++a) {
    if (!(r.hi[a] > r.lo[a]) || std::fabs((r.hi[a] - r.lo[a]) - side) > 2 * slack)
      return "bounds are not a cube";
    if (r.ranges[a].min < r.lo[a] - slack || r.ranges[a].max > r.hi[a] + slack ||
        r.ranges[a].min > r.ranges[a].max)
      return "position range outside the node bounds";
  }
  for (std::size_t c = 0; c < columns; ++c) {
    const ColumnRef& ref = r.columns[c];
    const std::size_t per = store.header().columns[c].components;
    if (ref.raw_size != r.count * per * element_bytes(ref.encoding))
      return "column " + store.header().columns[c].name + ": raw size does not match the count";
  }
  if (r.leaf()) {
    if (r.child_mask != 0 || r.first_child != kNoNode) return "leaf with children";
    if (r.subtree_count != r.count) return "leaf subtree count != count";
    if (r.displacement != 0.0) return "leaf with nonzero displacement";
    return "";
  }
  if (r.child_mask == 0 || r.first_child <= i || r.first_child + r.child_count() > nodes.size())
    return "inner node without valid children";
  std::uint64_t count = 0;
  double mass = 0.0;
  int k = 0;
  for (int o = 0; o < 8; ++o) {
    if (!(r.child_mask & (1u << o))) continue;
    const NodeRecord& c = nodes[r.first_child + k++];
    if (c.parent != i)
      return "child " + std::to_string(r.first_child + k - 1) + " names another parent";
    for (int a = 0; a < 3; ++a) {
      const double want = (o >> a & 1) ? 0.5 * (r.lo[a] + r.hi[a]) : r.lo[a];
      if (std::fabs(c.lo[a] - want) > slack) return "child bounds not an octant";
    }
    if (c.scale > r.scale) return "scale smaller than a child's";
    count += c.subtree_count;
    mass += c.mass;
  }
  if (count != r.subtree_count) return "subtree count != sum over children";
  if (std::fabs(mass - r.mass) > 1e-9 * r.mass) return "mass != sum over children";
  return "";
}

}  // namespace

VerifyReport verify_store(const std::string& path) {
  VerifyReport rep;
  try {
    StoreReader store(path);
    const auto& nodes = store.nodes();
    std::uint64_t leaves = 0;
    std::vector<std::pair<std::uint64_t, std::uint64_t>> extents;
    for (std::uint32_t i = 0; i < nodes.size(); ++i) {
      const NodeRecord& r = nodes[i];
      const std::string prefix =
          "node " + std::to_string(i) + " (level " + std::to_string(r.level) + "): ";
      if (std::string bad = check_structure(store, i); !bad.empty()) {
        rep.message = prefix + bad;
        return rep;
      }
      if (r.leaf()) leaves += r.count;
      ParticleBatch p;
      try {
        p = store.read_node(i);
      } catch (const InputError& e) {
        rep.message = prefix + e.what();
        return rep;
      }
      // Decoded values lie in the recorded ranges (float32 rounding allowed: 2^-24 relative).
      auto within = [](const std::vector<double>& v, const ValueRange& range) {
        const double tol = 6e-8 * std::max(std::fabs(range.min), std::fabs(range.max));
        for (double x : v)
          if (!(x >= range.min - tol && x <= range.max + tol)) return false;
        return true;
      };
      const std::vector<double>* cols[3] = {&p.x, &p.y, &p.z};
      for (int a = 0; a < 3; ++a)
        if (!within(*cols[a], r.ranges[a])) {
          rep.message = prefix + "decoded positions outside the recorded range";
          return rep;
        }
      for (std::size_t c = 1; c < store.header().columns.size(); ++c)
        if (!within(*p.column(store.header().columns[c].name), r.ranges[c + 2])) {
          rep.message = prefix + "column " + store.header().columns[c].name +
                        ": decoded values outside the recorded range";
          return rep;
        }
      double mass = 0.0;
      for (double m : p.mass) mass += m;
      if (std::fabs(mass - r.mass) > 1e-6 * r.mass) {
        rep.message = prefix + "decoded masses do not add up to the node mass";
        return rep;
      }
      for (const ColumnRef& ref : r.columns) {
        extents.emplace_back(ref.offset, ref.offset + ref.size);
        rep.payload_bytes += ref.size;
      }
      rep.frames_checked += r.columns.size();
      ++rep.nodes_checked;
    }
    std::sort(extents.begin(), extents.end());
    for (std::size_t k = 1; k < extents.size(); ++k)
      if (extents[k].first < extents[k - 1].second) {
        rep.message = "payload frames overlap at byte " + std::to_string(extents[k].first);
        return rep;
      }
    if (leaves != store.header().particle_count) {
      rep.message = "leaves hold " + std::to_string(leaves) + " particles, the header says " +
                    std::to_string(store.header().particle_count);
      return rep;
    }
    rep.ok = true;
    rep.message = "ok: " + std::to_string(rep.nodes_checked) + " nodes, " +
                  std::to_string(rep.frames_checked) + " frames, " + std::to_string(leaves) +
                  " particles";
  } catch (const std::exception& e) {
    rep.message = e.what();
  }
  return rep;
}

}  // namespace sphstream::formats
