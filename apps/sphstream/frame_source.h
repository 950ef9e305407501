// FrameSource: the particles each frame of `render` or `fly` gets. A snapshot is read once and
// every frame gets all of it; a LOD store is paged: per frame the LOD cut for that camera
// (lod_cut.h, coarsened to the frame's memory budget with fit_lod_quality), served by a Pager
// (runtime/pager) whose node cache carries nodes from frame to frame.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "formats/snapshot_reader.h"
#include "formats/store_reader.h"
#include "runtime/core/camera.h"
#include "runtime/core/periodic.h"
#include "runtime/pager/pager.h"

namespace sphstream::app {

struct SourceOptions {
  int particle_type = 0;
  std::string field = "density";     // the field rendered: its column is read too
  double quality = 1.0;              // λ asked for (stores)
  std::uint64_t frame_bytes = 0;     // budget for one frame's particles (stores)
  std::uint64_t cache_bytes = 0;     // node cache kept between frames (stores)
  std::uint64_t resident_bytes = 0;  // pinned top levels: the stand-ins of acquire_resident
  bool skip_bad = false;
  bool periodic = true;   // wrap and clip to the input's periodic box when it has one
  bool tile = false;      // instead: the box's periodic continuation fills space (needs a box)
  double tile_far = 0.0;  // tile: copies up to this distance from the eye (0: 2 box sides)
};

struct SourceFrame {
  std::vector<runtime::NodeBatch> batches;
  std::uint64_t particles = 0;
  double quality = 0.0;      // the λ used (stores); quality asked if it fit
  nlohmann::json lod;        // cut and pager figures of this frame (stores); null for snapshots
  double seconds = 0.0;      // time to get the particles (cut, reads, decoding, waiting)
  runtime::PeriodicBox box;  // enabled: the batches include the periodic images
  std::uint64_t periodic_images = 0;
  // Tiling: a world-space shift per batch (the box copy it stands for); empty otherwise.
  std::vector<glm::dvec3> shifts;
  std::size_t box_copies = 0;
};

class FrameSource {
 public:
  FrameSource(const std::vector<std::string>& inputs, const SourceOptions& options);
  ~FrameSource();

  bool is_store() const { return store_ != nullptr; }
  const formats::SnapshotInfo& info() const { return info_; }
  // The periodic box the field is wrapped into and clipped to (size 0: none).
  const runtime::PeriodicBox& periodic_box() const { return box_; }
  // Bounds of the data's kernel supports, for fitting a camera to the data.
  void support_bounds(glm::dvec3& lo, glm::dvec3& hi) const;

  // λ asked for from the next frame on (stores; `view`'s +/- keys).
  void set_quality(double quality) { options_.quality = quality; }
  // exact: the cut itself (waits for loads); otherwise resident nodes and stand-ins only.
  SourceFrame acquire(const runtime::ViewTransform& view, bool exact);
  // Starts loading what `view`'s cut needs (stores; a no-op for snapshots).
  void prefetch(const runtime::ViewTransform& view);
  void wait_idle();
  nlohmann::json pager_json() const;  // totals over all frames (stores)

 private:
  std::vector<std::uint32_t> cut(const runtime::ViewTransform& view, double* quality,
                                 nlohmann::json* lod) const;
  SourceFrame acquire_tiled(const runtime::ViewTransform& view, bool exact);
  void check_tiling() const;
  std::vector<glm::dvec3> box_copies(const runtime::ViewTransform& view) const;
  static std::vector<runtime::ViewTransform> copy_views(const runtime::ViewTransform& view,
                                                        const std::vector<glm::dvec3>& copies);
  runtime::FrameNodes serve(const std::vector<std::uint32_t>& nodes, bool exact);

  SourceOptions options_;
  formats::SnapshotInfo info_;
  runtime::NodeBatch snapshot_;         // snapshot input
  runtime::NodeBatch snapshot_images_;  // its periodic images, made once
  runtime::PeriodicBox box_;
  double reach_ = 0.0;  // the largest support radius 2h (tiling culls copies grown by it)
  glm::dvec3 support_lo_{0.0}, support_hi_{0.0};  // bounds of the kernel supports
  std::unique_ptr<formats::StoreReader> store_;
  std::unique_ptr<runtime::Pager> pager_;
};

}  // namespace sphstream::app
