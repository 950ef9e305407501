// GpuNodeCache: a frame's parts (a LOD store's nodes, a snapshot's parts) kept on the GPU from
// frame to frame, so that a fly-through uploads only the nodes new to its cut (`--gpu-cache`).
//
// A part is uploaded once: positions relative to the part's origin (the centre of its bounding
// box, in double) as float, with h and the mass. A frame applies the camera-relative offset per
// part on the GPU (resident_column.h): the view transform of the origin is made in double on
// the host, that of the small relative positions in float on the GPU, so precision holds at
// offsets of 10⁹ from the world origin, as it does for the host's camera-relative particles.
//
// Least recently used out first, like the host NodeCache (runtime/pager). Parts of the frame
// being drawn are not evicted while it is: a cut larger than the capacity is held for its frame
// and cut back to the capacity by end_frame().
#pragma once

#include <cstddef>
#include <cstdint>
#include <list>
#include <unordered_map>

#include <glm/glm.hpp>

#include "formats/particle_columns.h"
#include "runtime/gl/gl_objects.h"

namespace sphstream::runtime::gl {

struct GpuNode {
  Buffer pos_h;       // vec4 per particle: position − origin (float), h as stored
  Buffer mass;        // float per particle
  glm::dvec3 origin;  // world space
  std::size_t count = 0;
  std::uint64_t bytes = 0;
  std::uint64_t frame = 0;  // the last frame that drew it
};

// Bytes a part of n particles takes on the GPU.
constexpr std::uint64_t gpu_node_bytes(std::size_t n) { return std::uint64_t(n) * 20; }

struct GpuCacheStats {
  std::uint64_t resident_bytes = 0, resident_nodes = 0;
  std::uint64_t uploaded_bytes = 0, uploaded_nodes = 0;  // this frame's
  std::uint64_t hits = 0;                                // this frame's parts found resident
  std::uint64_t evicted_nodes = 0;                       // this frame's
  double upload_seconds = 0.0;                           // this frame's
};

class GpuNodeCache {
 public:
  GpuNodeCache(std::uint64_t capacity_bytes, GpuMemoryTally* tally)
      : capacity_(capacity_bytes), tally_(tally) {}

  std::uint64_t capacity() const { return capacity_; }
  // Starts a frame: its figures (stats()) count from here.
  void begin_frame();
  // The part resident under `key`, uploaded now if it is not (or if what is resident holds
  // another number of particles: a key reused for other particles).
  const GpuNode& acquire(std::uint64_t key, const formats::ParticleColumns& part);
  // Evicts the least recently used parts until the cache holds at most its capacity.
  void end_frame();
  const GpuCacheStats& stats() const { return stats_; }

 private:
  struct Entry {
    GpuNode node;
    std::list<std::uint64_t>::iterator at;  // in lru_
  };
  void evict_back();

  std::uint64_t capacity_;
  GpuMemoryTally* tally_;
  std::uint64_t frame_ = 0;
  std::uint64_t bytes_ = 0;
  std::list<std::uint64_t> lru_;  // most recent first
  std::unordered_map<std::uint64_t, Entry> entries_;
  GpuCacheStats stats_;
};

}  // namespace sphstream::runtime::gl
