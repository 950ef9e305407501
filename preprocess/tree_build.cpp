// Octree build and LOD merge in memory; see tree_build.h for the tree rule and node scale.
#include "preprocess/tree_build.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <numeric>
#include <stdexcept>

namespace sphstream::preprocess {
namespace {

NodeParticles slice(const formats::ParticleBatch& p, std::size_t b, std::size_t e) {
  NodeParticles out;
  auto cut = [&](const std::vector<double>& src, std::vector<double>& dst) {
    dst.assign(src.begin() + b, src.begin() + e);
  };
  cut(p.x, out.p.x);
  cut(p.y, out.p.y);
  cut(p.z, out.p.z);
  cut(p.h, out.p.h);
  cut(p.mass, out.p.mass);
  if (p.has_density()) cut(p.density, out.p.density);
  for (const auto& [name, column] : p.fields) cut(column, out.p.fields[name]);
  out.spread.assign(e - b, 0.0);
  return out;
}

}  // namespace

void NodeSink::emit(int level, std::uint64_t code, const RootCube& cube, const NodeParticles& np,
                    bool leaf, std::uint64_t subtree_count, double scale, std::uint8_t child_mask) {
  BuiltNode n;
  n.level = level;
  n.code = code;
  const Cell cell = cell_bounds(cube, level, code);
  n.rec.lo = cell.lo;
  n.rec.hi = cell.hi;
  n.rec.level = static_cast<std::uint32_t>(level);
  n.rec.flags = leaf ? 1 : 0;
  n.rec.child_mask = child_mask;
  n.rec.subtree_count = subtree_count;
  n.rec.scale = scale;
  n.rec.mass = std::accumulate(np.p.mass.begin(), np.p.mass.end(), 0.0);
  n.rec.displacement = leaf ? 0.0 : displacement(np);
  writer_.write_node(np.p, n.rec);
  std::lock_guard lock(mutex_);
  nodes_.push_back(std::move(n));
}

std::size_t NodeSink::record_count() const {
  std::lock_guard lock(mutex_);
  return nodes_.size();
}

std::vector<std::uint64_t> sort_by_key(formats::ParticleBatch& p, const RootCube& cube) {
  const std::size_t n = p.size();
  std::vector<std::uint64_t> keys(n);
  for (std::size_t i = 0; i < n; ++i) keys[i] = morton_key(cube, p.x[i], p.y[i], p.z[i]);
  std::vector<std::uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::uint32_t a, std::uint32_t b) { return keys[a] < keys[b]; });
  std::vector<double> tmp(n);
  auto permute = [&](std::vector<double>& col) {
    for (std::size_t i = 0; i < n; ++i) tmp[i] = col[order[i]];
    col.swap(tmp);
  };
  permute(p.x);
  permute(p.y);
  permute(p.z);
  permute(p.h);
  permute(p.mass);
  if (p.has_density()) permute(p.density);
  for (auto& [name, column] : p.fields) permute(column);
  std::vector<std::uint64_t> sorted(n);
  for (std::size_t i = 0; i < n; ++i) sorted[i] = keys[order[i]];
  return sorted;
}

SubtreeResult build_subtree(const formats::ParticleBatch& sorted,
                            const std::vector<std::uint64_t>& keys, std::size_t begin,
                            std::size_t end, int level, std::uint64_t code, const RootCube& cube,
                            const TreeConfig& config, NodeSink& sink) {
  const std::size_t n = end - begin;
  if (n <= config.leaf_capacity || level >= config.max_level) {
    SubtreeResult leaf;
    leaf.particles = slice(sorted, begin, end);
    const auto& h = leaf.particles.p.h;
    leaf.scale = *std::max_element(h.begin(), h.end());
    leaf.subtree_count = n;
    sink.emit(level, code, cube, leaf.particles, true, n, leaf.scale, 0);
    return leaf;
  }
  std::size_t bounds[9];
  for (int o = 0; o <= 8; ++o) {
    const std::uint64_t k = key_begin(level + 1, code * 8 + o);
    bounds[o] =
        o == 8 ? end
               : static_cast<std::size_t>(
                     std::lower_bound(keys.begin() + begin, keys.begin() + end, k) - keys.begin());
  }
  std::vector<SubtreeResult> children(8);
  auto build_child = [&](int o) {
    if (bounds[o + 1] > bounds[o])
      children[o] = build_subtree(sorted, keys, bounds[o], bounds[o + 1], level + 1, code * 8 + o,
                                  cube, config, sink);
  };
  if (n > config.parallel_threshold)
    tbb::parallel_for(0, 8, build_child);
  else
    for (int o = 0; o < 8; ++o) build_child(o);
  return make_inner(children, level, code, cube, config, sink);
}

SubtreeResult make_inner(std::vector<SubtreeResult>& children, int level, std::uint64_t code,
                         const RootCube& cube, const TreeConfig& config, NodeSink& sink) {
  std::vector<const NodeParticles*> parts;
  SubtreeResult out;
  std::uint8_t mask = 0;
  for (int o = 0; o < 8; ++o) {
    if (children[o].subtree_count == 0) continue;
    mask |= std::uint8_t(1u << o);
    parts.push_back(&children[o].particles);
    out.scale = std::max(out.scale, children[o].scale);
    out.subtree_count += children[o].subtree_count;
  }
  if (mask == 0) throw std::logic_error("inner node without children");
  const Cell cell = cell_bounds(cube, level, code);
  out.particles = merge_representatives(parts, cell.lo, cell.side, config.merge);
  for (double h : out.particles.p.h) out.scale = std::max(out.scale, h);
  // Children's particles are no longer needed once merged.
  for (auto& c : children) c = SubtreeResult{};
  sink.emit(level, code, cube, out.particles, false, out.subtree_count, out.scale, mask);
  return out;
}

std::vector<formats::NodeRecord> assemble_table(std::vector<BuiltNode> nodes) {
  std::sort(nodes.begin(), nodes.end(), [](const BuiltNode& a, const BuiltNode& b) {
    return a.level != b.level ? a.level < b.level : a.code < b.code;
  });
  auto find = [&](int level, std::uint64_t code) -> std::uint32_t {
    auto it = std::lower_bound(nodes.begin(), nodes.end(), std::make_pair(level, code),
                               [](const BuiltNode& n, const std::pair<int, std::uint64_t>& k) {
                                 return n.level != k.first ? n.level < k.first : n.code < k.second;
                               });
    if (it == nodes.end() || it->level != level || it->code != code) return formats::kNoNode;
    return static_cast<std::uint32_t>(it - nodes.begin());
  };
  std::vector<formats::NodeRecord> table;
  table.reserve(nodes.size());
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    formats::NodeRecord rec = std::move(nodes[i].rec);
    if (nodes[i].level > 0) {
      rec.parent = find(nodes[i].level - 1, nodes[i].code >> 3);
      if (rec.parent == formats::kNoNode) throw std::logic_error("octree node without parent");
    }
    if (!rec.leaf()) {
      const int o = __builtin_ctz(rec.child_mask);
      rec.first_child = find(nodes[i].level + 1, nodes[i].code * 8 + o);
      if (rec.first_child == formats::kNoNode) throw std::logic_error("missing child node");
    }
    table.push_back(std::move(rec));
  }
  return table;
}

}  // namespace sphstream::preprocess
