// Octree construction over particles in memory (one chunk, or the whole input when it fits) and
// the LOD merge of every inner node, bottom-up; plus the sink that writes each finished node's
// payload and collects its record, and the final assembly of the node table.
//
// Tree rule (the same in every pass, so chunked and in-memory builds give identical trees): a
// cell with more than leaf_capacity particles splits into its non-empty octants, unless it is at
// max_level (then it is a leaf above capacity: e.g. 10⁷ particles at one position).
// Leaves hold the original particles in key order (stable: input order within equal keys).
// Node scale: a leaf's is the largest h of its particles; an inner node's is the larger of its
// representatives' largest h and its children's scales (so scale never grows toward the leaves).
#pragma once

#include <cstdint>
#include <mutex>
#include <vector>

#include "formats/particle_batch.h"
#include "formats/store_layout.h"
#include "formats/store_writer.h"
#include "preprocess/lod_merge.h"
#include "preprocess/octree_key.h"

namespace sphstream::preprocess {

struct TreeConfig {
  std::uint32_t leaf_capacity = 4096;
  int max_level = 20;  // < kKeyLevels
  MergeConfig merge;
  std::size_t parallel_threshold = 1 << 16;  // subtrees above this many particles fork (TBB)
};

struct BuiltNode {
  int level = 0;
  std::uint64_t code = 0;
  formats::NodeRecord rec;  // links (parent, first_child) are set by assemble_table()
};

// Writes node payloads through the StoreWriter and keeps the records. Thread-safe.
class NodeSink {
 public:
  explicit NodeSink(formats::StoreWriter& writer) : writer_(writer) {}
  void emit(int level, std::uint64_t code, const RootCube& cube, const NodeParticles& np, bool leaf,
            std::uint64_t subtree_count, double scale, std::uint8_t child_mask);
  std::vector<BuiltNode> take() { return std::move(nodes_); }
  std::size_t record_count() const;

 private:
  formats::StoreWriter& writer_;
  mutable std::mutex mutex_;
  std::vector<BuiltNode> nodes_;
};

// What a finished subtree hands its parent.
struct SubtreeResult {
  NodeParticles particles;  // the subtree root's own particles (originals or representatives)
  double scale = 0;
  std::uint64_t subtree_count = 0;
};

// Sorts the batch by Morton key (stable), permuting every column in place; returns the keys.
std::vector<std::uint64_t> sort_by_key(formats::ParticleBatch& p, const RootCube& cube);

// Builds the subtree of cell (level, code) over sorted particles [begin, end) (all inside it).
SubtreeResult build_subtree(const formats::ParticleBatch& sorted,
                            const std::vector<std::uint64_t>& keys, std::size_t begin,
                            std::size_t end, int level, std::uint64_t code, const RootCube& cube,
                            const TreeConfig& config, NodeSink& sink);

// The inner node (level, code) from its children's results; children[o] empty (size 0) for
// absent octants. Emits the node and returns it.
SubtreeResult make_inner(std::vector<SubtreeResult>& children, int level, std::uint64_t code,
                         const RootCube& cube, const TreeConfig& config, NodeSink& sink);

// Table order: by (level, code), so that siblings are consecutive in octant order; sets parent,
// first_child and child_mask. Throws std::logic_error when a node's parent is missing.
std::vector<formats::NodeRecord> assemble_table(std::vector<BuiltNode> nodes);

}  // namespace sphstream::preprocess
