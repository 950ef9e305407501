// FrameSource: the particles each frame of `render`, `fly` and `view` gets. A snapshot is read
// once and every frame gets all of it; a LOD store is paged: per frame the LOD cut for that camera
// (lod_cut.h, coarsened to the frame's memory budget with fit_lod_quality), served by a Pager
// (runtime/pager) whose node cache carries nodes from frame to frame. Figures come back as
// structs (SourceFrame::lod, pager_stats()); the program turns them into JSON.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "formats/particle_columns.h"
#include "formats/snapshot_reader.h"
#include "formats/store_reader.h"
#include "runtime/core/camera.h"
#include "runtime/core/lod_cut.h"
#include "runtime/core/periodic.h"
#include "runtime/pager/pager.h"

namespace sphstream::runtime {

struct SourceOptions {
  int particle_type = 0;
  std::string field = "density";  // the field rendered: its column is read too
  bool density = true;            // read the density (false: the column mode of the density field)
  double quality = 1.0;           // λ asked for (stores)
  std::uint64_t frame_bytes = 0;  // budget for one frame's particles (stores)
  std::uint64_t cache_bytes = 0;  // node cache kept between frames (stores)
  std::uint64_t resident_bytes = 0;  // pinned top levels: the stand-ins of acquire_resident
  bool skip_bad = false;
  // Snapshots: read positions, h and masses where they lie in the files (SnapshotReader::map)
  // when the files allow it and frames are column images of the density without a periodic
  // box to wrap into; for renderers that read them so (Renderer::reads_world). Others would take
  // a copy per frame (prepare_frame).
  bool map = false;
  bool periodic = true;   // wrap and clip to the input's periodic box when it has one
  bool tile = false;      // instead: the box's periodic continuation fills space (needs a box)
  double tile_far = 0.0;  // tile: copies up to this distance from the eye (0: 2 box sides)
};

// Peak host bytes per particle handed to a renderer, measured (peak RSS over particles) on LOD
// cuts of 5e6-7.5e7 particles: column 137 B, dvr 120 B. The decoded nodes are freed after the
// view transform; what stays is ViewParticles (40-48 B) and the backend's per-particle staging.
// (Column frames of few enough nodes, mostly in view, skip ViewParticles and keep the nodes
// instead: world_particles.h; the bound holds for them too.)
// A frame's budget (SourceOptions::frame_bytes) holds this many bytes per particle of its cut.
constexpr std::uint64_t kRenderBytesPerParticle = 160;

// What acquire() returns from a store: the LOD cut itself, waiting for its loads (Exact), or what
// is resident now, with resident ancestors standing in for nodes still loading (Available).
enum class Fidelity { Exact, Available };

// A store frame's cut and paging figures.
struct LodFrameStats {
  double quality = 0.0, quality_asked = 0.0;
  std::uint64_t memory_budget_bytes = 0;
  std::uint64_t particle_budget = 0;  // the most particles the cut could hold
  std::uint64_t nodes_total = 0, nodes_visited = 0, nodes_selected = 0, nodes_culled = 0;
  std::uint64_t leaves_selected = 0, particles_selected = 0;
  std::uint64_t box_copies = 0;  // tiling: one cut per copy (visited/culled/leaves not summed)
  std::vector<std::uint32_t> nodes_skipped;  // failed their checksum (--skip-bad-nodes)
  // The nodes served (stand-ins included): how far they move the mass in view (lod_cut.h).
  CutDisplacement displacement;
  bool paged = false;  // the pager figures below are this frame's (not for tiled frames)
  std::uint64_t hits = 0, loaded = 0, missing = 0, stand_ins = 0, dropped = 0, nodes_served = 0;
  double wait_seconds = 0.0;
};

struct SourceFrame {
  std::vector<NodeBatch> batches;
  // Particles read where they lie (a FrameSource over ParticleColumns), in place of batches:
  // column frames of the density field read them as they are, other frames from a copy
  // (prepare_frame).
  std::vector<formats::ParticleColumns> columns;
  std::uint64_t particles = 0;
  double quality = 0.0;              // the λ used (stores); quality asked if it fit
  std::optional<LodFrameStats> lod;  // stores only
  // The field's range over the original particles under the frame's coarse nodes (stores; NaN
  // without coarse nodes or without the field in the store): render_frame widens a fitted
  // transfer-function range by it (RenderSettings::lod_value_min/max).
  double coarse_value_min = std::numeric_limits<double>::quiet_NaN();
  double coarse_value_max = std::numeric_limits<double>::quiet_NaN();
  double seconds = 0.0;  // time to get the particles (cut, reads, decoding, waiting)
  PeriodicBox box;       // enabled: the batches include the periodic images
  std::uint64_t periodic_images = 0;
  // Tiling: a world-space shift per batch (the box copy it stands for); empty otherwise.
  std::vector<glm::dvec3> shifts;
  std::size_t box_copies = 0;
  // One key per part, columns first, then batches (prepare_frame's order): the same key for
  // the same particles in every frame of this source (a store's node, a snapshot's part), a key
  // never used again for a batch made for this frame alone (a store cut's periodic images). A
  // renderer keeping parts resident on its device (Renderer::keeps_nodes) finds them by it.
  std::vector<std::uint64_t> keys;
};

class FrameSource {
 public:
  FrameSource(const std::vector<std::string>& inputs, const SourceOptions& options);
  // Particles already in memory (the Python module's arrays), served as a snapshot is: its
  // periodic box (info.box_size) located, wrapped or tiled as `options` say.
  FrameSource(NodeBatch particles, formats::SnapshotInfo info, const SourceOptions& options);
  // Particles borrowed, not copied (the Python module's float32 or float64 arrays as they lie),
  // validated by the caller; `keep_alive` holds what they point into. Without a periodic box:
  // std::invalid_argument when options would wrap or tile (the caller copies instead).
  FrameSource(formats::ParticleColumns particles, std::shared_ptr<const void> keep_alive,
              formats::SnapshotInfo info, const SourceOptions& options);
  ~FrameSource();

  bool is_store() const { return store_ != nullptr; }
  const formats::SnapshotInfo& info() const { return info_; }
  // The periodic box the field is wrapped into and clipped to (size 0: none).
  const PeriodicBox& periodic_box() const { return box_; }
  // Bounds of the data's kernel supports, for fitting a camera to the data.
  void support_bounds(glm::dvec3& lo, glm::dvec3& hi) const;

  // λ asked for from the next frame on (stores; `view`'s +/- keys).
  void set_quality(double quality) { options_.quality = quality; }
  // At most this many particles from the next frame on (stores; 0: the memory budget's only):
  // the cut is coarsened to fit, as for the memory budget (FrameBudget's choice).
  void set_particle_budget(std::uint64_t particles) { particle_budget_ = particles; }
  // The most particles a frame may hold: frame_bytes / kRenderBytesPerParticle, or the
  // particle budget when that is smaller.
  std::uint64_t max_particles() const;
  SourceFrame acquire(const ViewTransform& view, Fidelity fidelity);
  // Starts loading what `view`'s cut needs (stores; a no-op for snapshots).
  void prefetch(const ViewTransform& view);
  void wait_idle();
  // Totals over all frames (stores; nullopt for snapshots), and the cache's capacity.
  std::optional<PagerStats> pager_stats() const;
  std::uint64_t cache_capacity() const { return options_.cache_bytes; }

 private:
  std::vector<std::uint32_t> cut(const ViewTransform& view, LodFrameStats& lod) const;
  SourceFrame acquire_tiled(const ViewTransform& view, Fidelity fidelity);
  void adopt_snapshot(NodeBatch particles);
  // Sets support_lo_, support_hi_ and reach_ to the borrowed parts' supports' bounds and reach
  // (none is wrapped: no periodic box).
  void borrowed_bounds();
  void check_tiling() const;
  std::vector<glm::dvec3> box_copies(const ViewTransform& view) const;
  static std::vector<ViewTransform> copy_views(const ViewTransform& view,
                                               const std::vector<glm::dvec3>& copies);
  FrameNodes serve(const std::vector<std::uint32_t>& nodes, Fidelity fidelity);

  SourceOptions options_;
  std::uint64_t particle_budget_ = 0;
  formats::SnapshotInfo info_;
  NodeBatch snapshot_;                              // snapshot input
  std::vector<formats::ParticleColumns> borrowed_;  // or the borrowed particles, per part
  std::shared_ptr<const void> keep_alive_;          // what they point into
  NodeBatch snapshot_images_;                       // its periodic images, made once
  PeriodicBox box_;
  double reach_ = 0.0;  // the largest support radius 2h (tiling culls copies grown by it)
  glm::dvec3 support_lo_{0.0}, support_hi_{0.0};  // bounds of the kernel supports
  std::unique_ptr<formats::StoreReader> store_;
  // Per node, the field's {min, max} over its subtree's original particles (the leaves' ranges;
  // empty when the store lacks the field's column).
  std::vector<std::array<double, 2>> subtree_values_;
  void coarse_values(const formats::NodeRecord& node, std::uint32_t id, SourceFrame& f) const;
  std::unique_ptr<Pager> pager_;
  // SourceFrame::keys: this source's serial number in the high half, a node or part below.
  // Keys with the top bit set name batches made for one frame (never used again).
  std::uint64_t key(std::uint32_t id) const { return serial_ << 32 | id; }
  static std::uint64_t next_serial();
  static std::uint64_t one_frame_key();
  std::uint64_t serial_ = next_serial();
};

}  // namespace sphstream::runtime
