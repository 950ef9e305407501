// GpuNodeCache: parts resident on the GPU, least recently used out first (gpu_node_cache.h).
#include "runtime/gl/gpu_node_cache.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <chrono>
#include <limits>
#include <vector>

namespace sphstream::runtime::gl {

namespace {

constexpr std::size_t kBlock = 4096;

struct Bounds {
  glm::dvec3 lo{std::numeric_limits<double>::infinity()};
  glm::dvec3 hi{-std::numeric_limits<double>::infinity()};
};

// The centre of the part's bounding box: the origin its float positions are relative to.
glm::dvec3 origin_of(const formats::ParticleColumns& p) {
  const Bounds b = tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, p.size(), kBlock), Bounds{},
      [&](const auto& r, Bounds acc) {
        for (std::size_t i = r.begin(); i != r.end(); ++i) {
          const glm::dvec3 v(p.x[i], p.y[i], p.z[i]);
          acc.lo = glm::min(acc.lo, v);
          acc.hi = glm::max(acc.hi, v);
        }
        return acc;
      },
      [](Bounds a, const Bounds& b) {
        a.lo = glm::min(a.lo, b.lo);
        a.hi = glm::max(a.hi, b.hi);
        return a;
      });
  return p.size() ? 0.5 * (b.lo + b.hi) : glm::dvec3(0.0);
}

GpuNode upload(const formats::ParticleColumns& p, GpuMemoryTally* tally) {
  GpuNode node;
  node.count = p.size();
  node.origin = origin_of(p);
  std::vector<float> pos_h(4 * p.size()), mass(p.size());
  const glm::dvec3 o = node.origin;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, p.size(), kBlock), [&](const auto& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      pos_h[4 * i + 0] = float(p.x[i] - o.x);
      pos_h[4 * i + 1] = float(p.y[i] - o.y);
      pos_h[4 * i + 2] = float(p.z[i] - o.z);
      pos_h[4 * i + 3] = float(p.h[i]);
      mass[i] = float(p.mass[i]);
    }
  });
  node.pos_h = make_buffer(pos_h.size() * sizeof(float), tally, pos_h.data());
  node.mass = make_buffer(mass.size() * sizeof(float), tally, mass.data());
  node.bytes = gpu_node_bytes(p.size());
  return node;
}

}  // namespace

void GpuNodeCache::begin_frame() {
  ++frame_;
  stats_ = GpuCacheStats{};
  stats_.resident_bytes = bytes_;
  stats_.resident_nodes = entries_.size();
}

void GpuNodeCache::evict_back() {
  const std::uint64_t key = lru_.back();
  lru_.pop_back();
  auto it = entries_.find(key);
  bytes_ -= it->second.node.bytes;
  entries_.erase(it);
  ++stats_.evicted_nodes;
}

const GpuNode& GpuNodeCache::acquire(std::uint64_t key, const formats::ParticleColumns& part) {
  auto it = entries_.find(key);
  if (it != entries_.end() && it->second.node.count == part.size()) {
    lru_.splice(lru_.begin(), lru_, it->second.at);
    it->second.node.frame = frame_;
    ++stats_.hits;
    return it->second.node;
  }
  if (it != entries_.end()) {  // the key names other particles now
    bytes_ -= it->second.node.bytes;
    lru_.erase(it->second.at);
    entries_.erase(it);
  }
  // Room first (parts of earlier frames only), so that the GPU holds the capacity and one part.
  const std::uint64_t need = gpu_node_bytes(part.size());
  while (!lru_.empty() && bytes_ + need > capacity_ &&
         entries_.at(lru_.back()).node.frame != frame_)
    evict_back();
  const auto t0 = std::chrono::steady_clock::now();
  GpuNode node = upload(part, tally_);
  stats_.upload_seconds +=
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  node.frame = frame_;
  bytes_ += node.bytes;
  ++stats_.uploaded_nodes;
  stats_.uploaded_bytes += node.bytes;
  lru_.push_front(key);
  Entry& e = entries_[key];
  e.node = std::move(node);
  e.at = lru_.begin();
  return e.node;
}

void GpuNodeCache::end_frame() {
  while (!lru_.empty() && bytes_ > capacity_) evict_back();
  stats_.resident_bytes = bytes_;
  stats_.resident_nodes = entries_.size();
}

}  // namespace sphstream::runtime::gl
