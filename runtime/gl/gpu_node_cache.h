// GpuNodeCache: a frame's parts (a LOD store's nodes, a snapshot's parts) kept on the GPU from
// frame to frame, so that a fly-through uploads only the nodes new to its cut (`--gpu-cache`).
//
// A part is uploaded once: positions relative to the part's origin (the centre of its bounding
// box, in double) as float, with h, the mass and the density (0 where the part has none). A frame
// applies the camera-relative offset per part on the GPU (resident_column.h): the view transform of
// the origin is made in double on the host, that of the small relative positions in float on the
// GPU, so precision holds at offsets of 10⁹ from the world origin, as it does for the host's
// camera-relative particles.
//
// Parts live in a few large blocks (GpuArena below), not a buffer each: a frame's compute
// passes then take all the parts of a block in one dispatch, over a table of their ranges and
// offsets, where a dispatch per part cost a driver call per node — 17 000 calls a frame for the
// 5 700 nodes of a 10⁷-particle store's cut.
//
// Least recently used out first, like the host NodeCache (runtime/pager). Parts of the frame
// being drawn are not evicted while it is: a cut larger than the capacity is held for its frame
// and cut back to the capacity by end_frame(), which then keeps the parts the frame acquired
// first, so that the next frame of that cut uploads only what exceeds the capacity (plain LRU
// would evict exactly the parts the next frame asks for first, and upload the whole cut).
#pragma once

#include <cstddef>
#include <cstdint>
#include <list>
#include <map>
#include <memory>
#include <unordered_map>
#include <vector>

#include <glm/glm.hpp>

#include "formats/particle_columns.h"
#include "runtime/gl/gl_objects.h"

namespace sphstream::runtime::gl {

// Particles [first, first + n) of arena block `block` hold the part's particles
// [part_first, part_first + n).
struct GpuExtent {
  std::uint32_t block = 0;
  std::uint32_t first = 0, n = 0;
  std::size_t part_first = 0;
};

// Fixed-size blocks of particle storage: a vec4 (position − origin, h) and a vec2 (mass, density)
// per particle, each block's arrays small enough to bind as one SSBO (128 MiB is the guaranteed
// block size; a block's positions take 16 B a particle). Extents are allocated first fit and
// coalesced when freed; a block wholly free is released.
class GpuArena {
 public:
  GpuArena(std::uint32_t block_particles, GpuMemoryTally* tally)
      : block_particles_(block_particles), tally_(tally) {}
  std::uint32_t block_particles() const { return block_particles_; }
  // Room for n particles (n <= block_particles()).
  GpuExtent allocate(std::uint32_t n);
  void free(const GpuExtent& e);
  const Buffer& pos_h(std::uint32_t block) const { return blocks_[block]->pos_h; }
  const Buffer& mass_density(std::uint32_t block) const { return blocks_[block]->mass_density; }
  std::size_t blocks() const;  // held

 private:
  struct Block {
    Buffer pos_h, mass_density;
    std::map<std::uint32_t, std::uint32_t> free;  // first -> n, disjoint, not adjacent
    std::uint32_t used = 0;
  };
  std::uint32_t block_particles_;
  GpuMemoryTally* tally_;
  std::vector<std::unique_ptr<Block>> blocks_;  // null: released
};

struct GpuNode {
  std::vector<GpuExtent> extents;  // in the part's order
  glm::dvec3 origin{0.0};          // world space
  std::size_t count = 0;
  std::uint64_t bytes = 0;
  std::uint64_t frame = 0;   // the last frame that drew it
  bool has_density = false;  // uploaded with the part's density (else 0)
};

// Bytes a part of n particles takes on the GPU.
constexpr std::uint64_t gpu_node_bytes(std::size_t n) { return std::uint64_t(n) * 24; }

struct GpuCacheStats {
  std::uint64_t resident_bytes = 0, resident_nodes = 0;
  std::uint64_t uploaded_bytes = 0, uploaded_nodes = 0;  // this frame's
  std::uint64_t hits = 0;                                // this frame's parts found resident
  std::uint64_t evicted_nodes = 0;                       // this frame's
  double upload_seconds = 0.0;                           // this frame's
};

class GpuNodeCache {
 public:
  // Blocks of at most 2^22 particles (64 MiB of positions), fewer for a small capacity.
  GpuNodeCache(std::uint64_t capacity_bytes, GpuMemoryTally* tally);

  std::uint64_t capacity() const { return capacity_; }
  const GpuArena& arena() const { return arena_; }
  // Starts a frame: its figures (stats()) count from here.
  void begin_frame();
  // The part resident under `key`, uploaded now if it is not (or if what is resident holds
  // another number of particles: a key reused for other particles; or lacks the part's density).
  const GpuNode& acquire(std::uint64_t key, const formats::ParticleColumns& part);
  // Evicts parts until the cache holds at most its capacity: those of earlier frames least
  // recently used first, then this frame's most recently acquired.
  void end_frame();
  const GpuCacheStats& stats() const { return stats_; }

 private:
  struct Entry {
    GpuNode node;
    std::list<std::uint64_t>::iterator at;  // in lru_
  };
  void evict_back();
  void erase(std::unordered_map<std::uint64_t, Entry>::iterator it);
  GpuNode upload(const formats::ParticleColumns& part);

  std::uint64_t capacity_;
  GpuArena arena_;
  std::uint64_t frame_ = 0;
  std::uint64_t bytes_ = 0;
  std::list<std::uint64_t> lru_;  // most recent first
  std::unordered_map<std::uint64_t, Entry> entries_;
  GpuCacheStats stats_;
};

}  // namespace sphstream::runtime::gl
