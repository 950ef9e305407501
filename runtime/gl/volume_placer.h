// What the volume modes over resident parts share (resident_slabs.h on the full grid,
// resident_bricks.h on the adaptive one): the compute passes of shaders/volume_place.comp over
// the frame's resident parts, and the frame's depth range and settings resolved from the
// figures they find, as the host resolves them for ViewParticles (depth_fit.h, renderer.h's
// resolve_settings, opacity_length.h).
#pragma once

#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "runtime/core/renderer.h"
#include "runtime/gl/gl_program.h"
#include "runtime/gl/gpu_node_cache.h"
#include "runtime/gl/render_context.h"
#include "runtime/gl/resident_parts.h"
#include "runtime/gl/slab_march.h"

namespace sphstream::runtime::gl {

// volume_place.comp's programs, one per pass, over the frame's resident parts.
class VolumePlacer {
 public:
  static constexpr int kPasses = 8;
  // `density`: the parts carry their densities.
  VolumePlacer(RenderContext& rc, const Frame& frame, const ResidentParts& parts,
               const GpuArena& arena, bool density);
  const Program& program(int pass) const { return *programs_[pass]; }
  // Runs pass `pass` over every part (the range table bound again at binding 3, which the
  // resampling takes between passes), then a barrier for its results.
  void run(int pass);
  std::size_t dispatches() const { return dispatches_; }

 private:
  const ResidentParts& parts_;
  const GpuArena& arena_;
  const Buffer& table_;
  const Program* programs_[kPasses];
  std::size_t dispatches_ = 0;
};

// A volume frame over resident parts, resolved from the passes' figures.
struct VolumeFrame {
  DepthRange depth;  // fitted, with the user's near and far
  RenderSettings settings;
  std::size_t in_view = 0;
  bool weights = false;  // the particles carry volumes w = m/ρ
};

// Whether the frame's parts carry their densities (prepare_frame makes them agree).
bool parts_have_density(const WorldParticles& world);

// Passes 0-2: the frame's depth range, value range and default absorption, its settings
// resolved from them (stats: particles_in_view, the "depth" stage). Throws
// std::invalid_argument when the user's near is not in front of the far plane.
VolumeFrame resolve_volume_frame(RenderContext& rc, VolumePlacer& placer, const Frame& frame,
                                 bool density, RenderStats& stats);

// The frame's candidate arrays (view position and widened h at binding 6, q and w at 7 of the
// placing pass): entries (class, bucket) counted by one pass, then written by the next at their
// prefix offsets, class after class, bucket after bucket. At most capacity() particles: one
// SSBO block of positions, or fewer (max_candidates > 0; tests make it small).
class EntryArrays {
 public:
  EntryArrays(RenderContext& rc, int classes, std::size_t buckets, std::size_t max_candidates);
  std::size_t capacity() const { return capacity_; }
  std::size_t buckets() const { return buckets_; }
  // Zeroes the counts (binding 2) and the entries' maxima (binding 5) for a counting pass.
  void bind_for_count();
  // The counting pass's figures; returns the total.
  std::size_t read_counts();
  std::uint32_t count(int c, std::size_t b) const { return counts_[c * buckets_ + b]; }
  std::uint32_t maximum(int c, std::size_t b) const { return maxima_[c * buckets_ + b]; }
  // The offsets of the last read_counts(): class c from base(c) on, its bucket b at begin(c)[b]
  // after that (begin(c).back(): the class's size). Uploads the cursors (binding 2) and binds
  // the arrays (6, 7) for the placing pass; false when there is nothing to place.
  bool bind_for_place();
  std::size_t base(int c) const { return base_[c]; }
  const std::vector<std::size_t>& begin(int c) const { return begin_[c]; }
  const Buffer& pos_h() const { return *pos_; }
  const Buffer& weights() const { return *weights_; }
  std::size_t align() const { return align_; }  // particles per binding offset alignment
  std::size_t max_block() const { return max_block_; }

 private:
  RenderContext& rc_;
  int classes_;
  std::size_t buckets_, entries_, capacity_, align_ = 1, max_block_ = 0;
  std::vector<std::uint32_t> counts_, maxima_;
  std::vector<std::size_t> base_;
  std::vector<std::vector<std::size_t>> begin_;
  const Buffer* pos_ = nullptr;
  const Buffer* weights_ = nullptr;
};

// A class's particles in the frame's candidate arrays (EntryArrays), its buckets' ranges;
// candidates() is the grid's (resident_slabs.cpp, resident_bricks.cpp).
class ResidentClass : public SlabClass {
 public:
  ResidentClass(int level, bool large, bool lod, const EntryArrays& arrays, int c);
  std::size_t size() const override { return begin_.back(); }
  std::size_t capacity() const override { return capacity_; }
  std::size_t bind(std::size_t a, std::size_t b) override;

 protected:
  // Buckets [first, end) as a range of the class.
  std::pair<std::size_t, std::size_t> buckets(std::size_t first, std::size_t end) const {
    return {begin_[first], std::max(begin_[first], begin_[end])};
  }

 private:
  std::size_t base_;
  std::vector<std::size_t> begin_;
  const Buffer& pos_;
  const Buffer& weights_;
  std::size_t align_, capacity_;
};

}  // namespace sphstream::runtime::gl
