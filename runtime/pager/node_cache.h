// NodeCache: decoded store nodes kept in host memory between frames, least recently used
// evicted first once the bytes held exceed the capacity. Entries are shared: a frame holding a
// node keeps it alive after eviction, so eviction never invalidates a frame in flight; the
// capacity bounds what the cache itself retains. Not thread-safe (the Pager locks around it).
#pragma once

#include <cstdint>
#include <list>
#include <memory>
#include <unordered_map>

#include "formats/particle_batch.h"

namespace sphstream::runtime {

using NodeBatch = std::shared_ptr<const formats::ParticleBatch>;

// Bytes a decoded batch holds (its columns' payloads).
std::uint64_t batch_bytes(const formats::ParticleBatch& b);

class NodeCache {
 public:
  explicit NodeCache(std::uint64_t capacity_bytes) : capacity_(capacity_bytes) {}

  // The node's batch and marks it most recently used, or null.
  NodeBatch find(std::uint32_t node);
  bool contains(std::uint32_t node) const { return entries_.count(node) != 0; }
  // Inserts (or replaces) and evicts least recently used entries while over capacity; an entry
  // larger than the whole capacity is not kept. Returns the number of entries evicted.
  std::size_t insert(std::uint32_t node, NodeBatch batch);

  std::uint64_t bytes() const { return bytes_; }
  std::uint64_t capacity() const { return capacity_; }
  std::size_t size() const { return entries_.size(); }

 private:
  struct Entry {
    NodeBatch batch;
    std::uint64_t bytes;
    std::list<std::uint32_t>::iterator lru;  // position in lru_ (front = most recent)
  };
  std::uint64_t capacity_, bytes_ = 0;
  std::unordered_map<std::uint32_t, Entry> entries_;
  std::list<std::uint32_t> lru_;
};

}  // namespace sphstream::runtime
