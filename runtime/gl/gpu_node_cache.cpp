// GpuNodeCache: parts resident on the GPU in arena blocks, least recently used out first
// (gpu_node_cache.h).
#include "runtime/gl/gpu_node_cache.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <chrono>
#include <iterator>
#include <limits>
#include <stdexcept>

namespace sphstream::runtime::gl {

namespace {

constexpr std::size_t kGrain = 4096;

struct Bounds {
  glm::dvec3 lo{std::numeric_limits<double>::infinity()};
  glm::dvec3 hi{-std::numeric_limits<double>::infinity()};
};

// The centre of the part's bounding box: the origin its float positions are relative to.
glm::dvec3 origin_of(const formats::ParticleColumns& p) {
  const Bounds b = tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, p.size(), kGrain), Bounds{},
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

}  // namespace

GpuExtent GpuArena::allocate(std::uint32_t n) {
  if (n == 0 || n > block_particles_) throw std::logic_error("GpuArena: extent of a bad size");
  for (std::uint32_t b = 0; b < blocks_.size(); ++b) {
    if (!blocks_[b]) continue;
    auto& free = blocks_[b]->free;
    for (auto it = free.begin(); it != free.end(); ++it) {
      if (it->second < n) continue;
      const std::uint32_t first = it->first, left = it->second - n;
      free.erase(it);
      if (left > 0) free.emplace(first + n, left);
      blocks_[b]->used += n;
      return {b, first, n, 0};
    }
  }
  auto block = std::make_unique<Block>();
  block->pos_h = make_buffer(std::size_t(block_particles_) * 16, tally_);
  block->mass_density = make_buffer(std::size_t(block_particles_) * 8, tally_);
  if (n < block_particles_) block->free.emplace(n, block_particles_ - n);
  block->used = n;
  auto slot = std::find(blocks_.begin(), blocks_.end(), nullptr);
  if (slot == blocks_.end()) slot = blocks_.insert(blocks_.end(), nullptr);
  *slot = std::move(block);
  return {std::uint32_t(slot - blocks_.begin()), 0, n, 0};
}

void GpuArena::free(const GpuExtent& e) {
  Block& block = *blocks_[e.block];
  block.used -= e.n;
  if (block.used == 0) {  // wholly free: its memory goes back
    blocks_[e.block].reset();
    return;
  }
  std::uint32_t first = e.first, n = e.n;
  auto next = block.free.lower_bound(first);
  if (next != block.free.end() && next->first == first + n) {
    n += next->second;
    next = block.free.erase(next);
  }
  if (next != block.free.begin()) {
    auto prev = std::prev(next);
    if (prev->first + prev->second == first) {
      prev->second += n;
      return;
    }
  }
  block.free.emplace(first, n);
}

std::size_t GpuArena::blocks() const {
  return std::size_t(
      std::count_if(blocks_.begin(), blocks_.end(), [](const auto& b) { return b != nullptr; }));
}

GpuNodeCache::GpuNodeCache(std::uint64_t capacity_bytes, GpuMemoryTally* tally)
    : capacity_(capacity_bytes),
      arena_(
          std::uint32_t(std::clamp<std::uint64_t>(capacity_bytes / gpu_node_bytes(1) / 4,
                                                  std::uint64_t(1) << 16, std::uint64_t(1) << 22)),
          tally) {}

GpuNode GpuNodeCache::upload(const formats::ParticleColumns& p) {
  GpuNode node;
  node.count = p.size();
  node.origin = origin_of(p);
  node.bytes = gpu_node_bytes(p.size());
  const glm::dvec3 o = node.origin;
  node.has_density = p.has_density();
  std::vector<float> pos_h, mass_density;
  for (std::size_t a = 0; a < p.size(); a += arena_.block_particles()) {
    const std::uint32_t n =
        std::uint32_t(std::min<std::size_t>(arena_.block_particles(), p.size() - a));
    GpuExtent e = arena_.allocate(n);
    e.part_first = a;
    pos_h.resize(4 * std::size_t(n));
    mass_density.resize(2 * std::size_t(n));
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, kGrain), [&](const auto& r) {
      for (std::size_t k = r.begin(); k != r.end(); ++k) {
        const std::size_t i = a + k;
        pos_h[4 * k + 0] = float(p.x[i] - o.x);
        pos_h[4 * k + 1] = float(p.y[i] - o.y);
        pos_h[4 * k + 2] = float(p.z[i] - o.z);
        pos_h[4 * k + 3] = float(p.h[i]);
        mass_density[2 * k + 0] = float(p.mass[i]);
        mass_density[2 * k + 1] = node.has_density ? float(p.density[i]) : 0.0f;
      }
    });
    glNamedBufferSubData(arena_.pos_h(e.block).id(), GLintptr(16 * std::size_t(e.first)),
                         GLsizeiptr(16 * std::size_t(n)), pos_h.data());
    glNamedBufferSubData(arena_.mass_density(e.block).id(), GLintptr(8 * std::size_t(e.first)),
                         GLsizeiptr(8 * std::size_t(n)), mass_density.data());
    node.extents.push_back(e);
  }
  return node;
}

void GpuNodeCache::begin_frame() {
  ++frame_;
  stats_ = GpuCacheStats{};
  stats_.resident_bytes = bytes_;
  stats_.resident_nodes = entries_.size();
}

void GpuNodeCache::erase(std::unordered_map<std::uint64_t, Entry>::iterator it) {
  bytes_ -= it->second.node.bytes;
  for (const GpuExtent& e : it->second.node.extents) arena_.free(e);
  lru_.erase(it->second.at);
  entries_.erase(it);
}

void GpuNodeCache::evict_back() {
  erase(entries_.find(lru_.back()));
  ++stats_.evicted_nodes;
}

const GpuNode& GpuNodeCache::acquire(std::uint64_t key, const formats::ParticleColumns& part) {
  auto it = entries_.find(key);
  // Resident as it is unless the key now names other particles, or the part has a density that
  // was not uploaded (a column frame's source, then a volume frame's).
  if (it != entries_.end() && it->second.node.count == part.size() &&
      (it->second.node.has_density || !part.has_density())) {
    lru_.splice(lru_.begin(), lru_, it->second.at);
    it->second.node.frame = frame_;
    ++stats_.hits;
    return it->second.node;
  }
  if (it != entries_.end()) erase(it);
  // Room first (parts of earlier frames only), so that the GPU holds the capacity and one part.
  const std::uint64_t need = gpu_node_bytes(part.size());
  while (!lru_.empty() && bytes_ + need > capacity_ &&
         entries_.at(lru_.back()).node.frame != frame_)
    evict_back();
  const auto t0 = std::chrono::steady_clock::now();
  GpuNode node = upload(part);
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
  // Parts of earlier frames first, least recently used first. Then, where the frame's own parts
  // exceed the capacity, its most recently acquired: the next frame of a cut larger than the
  // cache then finds the same first parts resident and uploads only the rest, where evicting
  // the frame's least recent (its first) would make every part of that cut a miss again.
  while (!lru_.empty() && bytes_ > capacity_ && entries_.at(lru_.back()).node.frame != frame_)
    evict_back();
  while (!lru_.empty() && bytes_ > capacity_) {
    erase(entries_.find(lru_.front()));
    ++stats_.evicted_nodes;
  }
  stats_.resident_bytes = bytes_;
  stats_.resident_nodes = entries_.size();
}

}  // namespace sphstream::runtime::gl
