#include "formats/store_validate.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "formats/input_error.h"

namespace sphstream::formats {
namespace {

bool finite3(const std::array<double, 3>& v) {
  return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]);
}

std::size_t element_bytes(ColumnEncoding e) {
  return e == ColumnEncoding::F32 || e == ColumnEncoding::Q32 ? 4 : 8;
}

bool known_encoding(ColumnEncoding e, bool position) {
  return e == ColumnEncoding::F64 ||
         (position ? e == ColumnEncoding::Q32 : e == ColumnEncoding::F32);
}

// The checks of one node that need no other node.
std::string own_problem(const StoreHeader& h, const NodeRecord& r, std::uint64_t payload_end) {
  const std::size_t columns = h.columns.size();
  if (r.columns.size() != columns || r.ranges.size() != columns + 2) return "columns: bad count";
  if (!finite3(r.lo) || !finite3(r.hi)) return "bounds: not finite";
  if (!(std::isfinite(r.scale) && r.scale > 0.0)) return fmt::format("scale: {}, not > 0", r.scale);
  if (!(std::isfinite(r.mass) && r.mass > 0.0)) return fmt::format("mass: {}, not > 0", r.mass);
  if (!(std::isfinite(r.displacement) && r.displacement >= 0.0))
    return fmt::format("displacement: {}, not >= 0", r.displacement);
  if (r.count == 0 || r.count > r.subtree_count || r.subtree_count > h.particle_count)
    return fmt::format("count: {} of a subtree of {}, the store holding {}", r.count,
                       r.subtree_count, h.particle_count);
  for (std::size_t k = 0; k < r.ranges.size(); ++k) {
    const ValueRange& v = r.ranges[k];
    if (!(std::isfinite(v.min) && std::isfinite(v.max) && v.min <= v.max))
      return fmt::format("ranges[{}]: [{}, {}] not finite and ordered", k, v.min, v.max);
  }
  for (std::size_t c = 0; c < columns; ++c) {
    const ColumnRef& ref = r.columns[c];
    const std::string& name = h.columns[c].name;
    if (!known_encoding(ref.encoding, c == 0))
      return fmt::format("column {}: unknown encoding {}", name, unsigned(ref.encoding));
    if (ref.encoding == ColumnEncoding::Q32 && (ref.bits < 1 || ref.bits > 32))
      return fmt::format("column {}: {} quantisation bits", name, ref.bits);
    // Compared as a quotient, so that a huge count cannot wrap the product.
    const std::uint64_t per = std::uint64_t(h.columns[c].components) * element_bytes(ref.encoding);
    if (ref.raw_size % per != 0 || ref.raw_size / per != r.count)
      return fmt::format("column {}: raw size {} is not count {} x {} bytes", name, ref.raw_size,
                         r.count, per);
    // offset + size may wrap: compare against what is left of the payload instead.
    if (ref.offset < kPreambleSize || ref.offset > payload_end ||
        ref.size > payload_end - ref.offset)
      return fmt::format("column {}: bytes [{}, +{}) outside the payload", name, ref.offset,
                         ref.size);
  }
  if (r.leaf() && (r.child_mask != 0 || r.first_child != kNoNode))
    return "first_child: a leaf with children";
  if (r.leaf() && r.subtree_count != r.count) return "subtree_count: a leaf's differs from count";
  return "";
}

}  // namespace

void check_store_header(const StoreHeader& h, const std::string& path) {
  std::set<std::string> names;
  for (std::size_t c = 0; c < h.columns.size(); ++c) {
    const ColumnSchema& col = h.columns[c];
    if (!names.insert(col.name).second)
      throw InputError(path, "header.columns", std::int64_t(c), "duplicate column " + col.name);
    if (c > 0 && col.components != 1)
      throw InputError(
          path, "header.columns", std::int64_t(c),
          fmt::format("{} has {} components; scalars have 1", col.name, col.components));
  }
  for (const char* required : {"SmoothingLength", "Masses"})
    if (!names.count(required))
      throw InputError(path, "header.columns", -1, std::string("no ") + required + " column");
  if (h.kernel != "m4" && h.kernel != "wendland2")
    throw InputError(path, "header.kernel", -1, "unknown kernel \"" + h.kernel + "\"");
  if (!(std::isfinite(h.box_size) && h.box_size >= 0.0))
    throw InputError(path, "header.box_size", -1,
                     fmt::format("{}, not finite and >= 0", h.box_size));
  if (!(std::isfinite(h.total_mass) && h.total_mass > 0.0))
    throw InputError(path, "header.total_mass", -1, fmt::format("{}, not > 0", h.total_mass));
  if (h.particle_count == 0) throw InputError(path, "header.particle_count", -1, "is 0");
  if (!finite3(h.root_lo) || !finite3(h.root_hi) || !finite3(h.data_lo) || !finite3(h.data_hi))
    throw InputError(path, "header.root_bounds", -1, "root or data bounds not finite");
  for (int a = 0; a < 3; ++a)
    if (!(h.root_lo[a] < h.root_hi[a]) || h.data_lo[a] < h.root_lo[a] ||
        h.data_hi[a] > h.root_hi[a] || h.data_lo[a] > h.data_hi[a])
      throw InputError(path, "header.root_bounds", a,
                       "the root cube does not hold the data bounds along this axis");
}

std::string node_problem(const StoreHeader& h, const std::vector<NodeRecord>& nodes,
                         std::uint32_t i, std::uint64_t payload_end) {
  const NodeRecord& r = nodes[i];
  if (std::string own = own_problem(h, r, payload_end); !own.empty()) return own;
  if (i == 0 && (r.parent != kNoNode || r.level != 0)) return "parent: the root has one, or level";
  if (i != 0 && (r.parent >= i || nodes[r.parent].level + 1 != r.level))
    return fmt::format("parent: {} is not before node {} one level up", r.parent, i);
  if (r.leaf()) return "";
  // 64-bit sums: first_child + count near 2^32 must not wrap into range.
  if (r.child_mask == 0 || r.first_child <= i ||
      std::uint64_t(r.first_child) + std::uint64_t(r.child_count()) > nodes.size())
    return fmt::format("first_child: {} (mask {:#x}) not after node {} inside the {} nodes",
                       r.first_child, unsigned(r.child_mask), i, nodes.size());
  std::uint64_t sum = 0;
  for (int k = 0; k < r.child_count(); ++k) {
    const NodeRecord& c = nodes[r.first_child + std::uint32_t(k)];
    if (c.parent != i) return fmt::format("first_child: child {} names another parent", k);
    sum += c.subtree_count;
  }
  if (sum != r.subtree_count)
    return fmt::format("subtree_count: {}, its children's add up to {}", r.subtree_count, sum);
  return "";
}

void check_node_table(const StoreHeader& h, const std::vector<NodeRecord>& nodes,
                      std::uint64_t payload_end, const std::string& path) {
  check_store_header(h, path);
  std::uint64_t leaves = 0;
  for (std::uint32_t i = 0; i < nodes.size(); ++i) {
    if (std::string bad = node_problem(h, nodes, i, payload_end); !bad.empty())
      throw InputError(path, "node", i, bad);
    if (nodes[i].leaf()) leaves += nodes[i].count;
  }
  if (leaves != h.particle_count)
    throw InputError(path, "header.particle_count", -1,
                     fmt::format("{}, the leaves hold {}", h.particle_count, leaves));
  const NodeRecord& root = nodes.front();
  if (root.subtree_count != h.particle_count)
    throw InputError(path, "node", 0, "subtree_count: not the header's particle count");
  // Summed in another order than the root's stored particles: rounding only.
  if (std::fabs(root.mass - h.total_mass) > 1e-6 * h.total_mass)
    throw InputError(path, "header.total_mass", -1,
                     fmt::format("{}, the root node's mass is {}", h.total_mass, root.mass));
  if (root.lo != h.root_lo || root.hi != h.root_hi)
    throw InputError(path, "header.root_bounds", -1, "not the root node's cell");
}

}  // namespace sphstream::formats
