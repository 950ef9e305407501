// Pager: the nodes of a LOD store that a sequence of frames needs (DESIGN.md, "Pager"): each
// frame's cut (lod_cut.h) is served from the host NodeCache, missing nodes are read and decoded
// on the TBB pool (StoreReader::read_node is thread-safe), and the next frame's cut can be
// requested while the current one renders.
//
// Two ways to serve a frame:
// - acquire(): exact. Prefetched nodes are waited for and the other missing ones read on the
//   spot (in parallel); the result is the cut itself, so a frame equals `render` of the same
//   camera.
// - acquire_resident(): never waits. A missing node is stood in for by its nearest resident
//   ancestor, which represents its whole subtree with the same mass, centre of mass and volume
//   (DESIGN.md, Level of detail); cut nodes under a stand-in are dropped so nothing is counted
//   twice. The missing nodes are requested. The top levels of the tree, up to resident_bytes,
//   are loaded when the pager opens and never evicted, so a stand-in always exists.
#pragma once

#include <cstdint>
#include <mutex>
#include <span>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include <oneapi/tbb/task_group.h>

#include "formats/store_reader.h"
#include "runtime/pager/node_cache.h"

namespace sphstream::runtime {

struct PagerOptions {
  std::vector<std::string> columns;         // store columns to decode (empty = all)
  std::uint64_t cache_bytes = 1ull << 30;   // NodeCache capacity
  std::uint64_t resident_bytes = 64 << 20;  // pinned top levels (at least the root)
  bool skip_bad = false;  // a node failing its checksum is left out (listed) instead of thrown
};

// What one frame got.
struct FrameNodes {
  std::vector<std::uint32_t> nodes;    // served, in table order (stand-ins included)
  std::vector<NodeBatch> batches;      // one per node
  std::uint64_t hits = 0;              // cut nodes found resident
  std::uint64_t loaded = 0;            // cut nodes read from the store for this frame (waited for)
  std::uint64_t missing = 0;           // cut nodes not resident (acquire_resident only)
  std::uint64_t stand_ins = 0;         // ancestors served in their place
  std::uint64_t dropped = 0;           // resident cut nodes under a stand-in
  std::vector<std::uint32_t> skipped;  // failed their checksum (skip_bad)
  double wait_seconds = 0.0;           // time acquire() waited for loads
  std::uint64_t particles() const;
};

struct PagerStats {
  std::uint64_t nodes_read = 0, bytes_decoded = 0, evictions = 0;
  std::uint64_t cache_bytes = 0, cache_nodes = 0, resident_nodes = 0, resident_bytes_used = 0;
};

class Pager {
 public:
  Pager(const formats::StoreReader& store, PagerOptions options);
  ~Pager();  // waits for loads in flight
  Pager(const Pager&) = delete;
  Pager& operator=(const Pager&) = delete;

  // Starts loading the nodes neither cached nor in flight; returns at once.
  void request(std::span<const std::uint32_t> nodes);
  FrameNodes acquire(std::span<const std::uint32_t> cut);
  FrameNodes acquire_resident(std::span<const std::uint32_t> cut);
  // Waits until no load is in flight (tests, and the end of a fly-through).
  void wait_idle();
  PagerStats stats() const;

 private:
  // The node's batch if cached or pinned (mutex_ held).
  NodeBatch resident(std::uint32_t node);
  void start_load(std::uint32_t node);  // mutex_ held; node neither resident nor in flight
  void finish_load(std::uint32_t node, NodeBatch batch);  // null batch: the read failed

  const formats::StoreReader& store_;
  PagerOptions options_;
  mutable std::mutex mutex_;
  NodeCache cache_;
  std::unordered_map<std::uint32_t, NodeBatch> pinned_;
  std::unordered_set<std::uint32_t> in_flight_;  // requested loads not finished yet
  PagerStats stats_;
  tbb::task_group loads_;
};

}  // namespace sphstream::runtime
