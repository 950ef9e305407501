#include "runtime/pager/node_cache.h"

namespace sphstream::runtime {

std::uint64_t batch_bytes(const formats::ParticleBatch& b) {
  std::uint64_t n = 0;
  for (const auto* c : {&b.x, &b.y, &b.z, &b.h, &b.mass, &b.density}) n += c->size();
  for (const auto& [name, column] : b.fields) n += column.size();
  return n * sizeof(double);
}

NodeBatch NodeCache::find(std::uint32_t node) {
  auto it = entries_.find(node);
  if (it == entries_.end()) return nullptr;
  lru_.splice(lru_.begin(), lru_, it->second.lru);
  return it->second.batch;
}

std::size_t NodeCache::insert(std::uint32_t node, NodeBatch batch) {
  if (auto it = entries_.find(node); it != entries_.end()) {
    bytes_ -= it->second.bytes;
    lru_.erase(it->second.lru);
    entries_.erase(it);
  }
  const std::uint64_t bytes = batch_bytes(*batch);
  if (bytes > capacity_) return 0;
  lru_.push_front(node);
  entries_.emplace(node, Entry{std::move(batch), bytes, lru_.begin()});
  bytes_ += bytes;
  std::size_t evicted = 0;
  while (bytes_ > capacity_) {
    const std::uint32_t victim = lru_.back();
    auto it = entries_.find(victim);
    bytes_ -= it->second.bytes;
    entries_.erase(it);
    lru_.pop_back();
    ++evicted;
  }
  return evicted;
}

}  // namespace sphstream::runtime
