// Snapshots and paged LOD stores as frames of particles (frame_source.h).
#include "runtime/stream/frame_source.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <optional>
#include <stdexcept>
#include <unordered_map>

#include "formats/input_error.h"
#include "runtime/core/lod_cut.h"
#include "runtime/core/stage_timer.h"
#include "runtime/core/view_particles.h"

namespace sphstream::runtime {
namespace {

// Per node, {min, max} of range `r` (lod_cut.h's record ranges: x, y, z, then the columns from 1)
// over its subtree's leaves: children come after their parent in the table (store_validate.cpp),
// so one pass from the end visits them first.
std::vector<std::array<double, 2>> subtree_ranges(const std::vector<formats::NodeRecord>& nodes,
                                                  int r) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  std::vector<std::array<double, 2>> out(nodes.size(), {kInf, -kInf});
  for (std::size_t i = nodes.size(); i-- > 0;) {
    const formats::NodeRecord& n = nodes[i];
    if (n.leaf()) {
      if (n.count > 0 && std::size_t(r) < n.ranges.size())
        out[i] = {n.ranges[r].min, n.ranges[r].max};
      continue;
    }
    for (int c = 0; c < n.child_count(); ++c) {
      const auto& sub = out[n.first_child + std::uint32_t(c)];
      out[i] = {std::min(out[i][0], sub[0]), std::max(out[i][1], sub[1])};
    }
  }
  return out;
}

}  // namespace

std::uint64_t FrameSource::next_serial() {
  static std::atomic<std::uint64_t> serial{0};
  return ++serial & 0x7fffffff;  // the top bit is one_frame_key's
}

std::uint64_t FrameSource::one_frame_key() {
  static std::atomic<std::uint64_t> count{0};
  return std::uint64_t(1) << 63 | count++;
}

FrameSource::FrameSource(const std::vector<std::string>& inputs, const SourceOptions& o)
    : options_(o) {
  if (inputs.size() == 1 && is_store_file(inputs[0])) {
    store_ = std::make_unique<formats::StoreReader>(inputs[0]);
    PagerOptions po;
    po.columns = {"position", "SmoothingLength", "Masses"};
    if (o.density && store_->column_index("Density") >= 0) po.columns.push_back("Density");
    if (!FieldSpec{o.field}.is_density()) {
      if (store_->column_index(o.field) < 0)
        throw formats::InputError(
            inputs[0], o.field, -1,
            "not in this store (`preprocess --fields " + o.field + "` keeps it)");
      po.columns.push_back(o.field);
    }
    po.cache_bytes = o.cache_bytes;
    po.resident_bytes = o.resident_bytes;
    po.skip_bad = o.skip_bad;
    pager_ = std::make_unique<Pager>(*store_, po);
    info_.files = inputs;
    info_.format = "sphstream-store";
    info_.hsml_convention = store_->header().smoothing_length;
    info_.count = store_->header().particle_count;
    info_.box_size = store_->header().box_size;
    const auto& hd = store_->header();
    if (o.periodic)
      box_ =
          locate_periodic_box(hd.box_size, glm::dvec3(hd.data_lo[0], hd.data_lo[1], hd.data_lo[2]),
                              glm::dvec3(hd.data_hi[0], hd.data_hi[1], hd.data_hi[2]));
    // The root's scale bounds every smoothing length in the store.
    reach_ = store_->nodes().empty() ? 0.0 : 2.0 * store_->nodes()[0].scale;
    support_lo_ = glm::dvec3(hd.data_lo[0], hd.data_lo[1], hd.data_lo[2]) - reach_;
    support_hi_ = glm::dvec3(hd.data_hi[0], hd.data_hi[1], hd.data_hi[2]) + reach_;
    check_tiling();
    const int field_column =
        store_->column_index(FieldSpec{o.field}.is_density() ? "Density" : o.field);
    if (field_column >= 1) subtree_values_ = subtree_ranges(store_->nodes(), field_column + 2);
    return;
  }
  formats::ReadOptions read_options;
  read_options.particle_type = o.particle_type;
  read_options.density = o.density;
  if (!FieldSpec{o.field}.is_density()) read_options.fields = {o.field};
  const std::unique_ptr<formats::SnapshotReader> reader =
      formats::open_snapshot(inputs, read_options);
  info_ = reader->info();
  if (o.map && !o.density && FieldSpec{o.field}.is_density() && !o.tile &&
      !(o.periodic && info_.box_size > 0.0))
    if (std::optional<formats::SnapshotReader::Mapped> m = reader->map()) {
      borrowed_ = std::move(m->parts);
      keep_alive_ = std::move(m->mapping);
      borrowed_bounds();
      return;
    }
  // Read from the reader that declined to map: opening the files again cost a second pass over
  // every part's header.
  adopt_snapshot(
      std::make_shared<const formats::ParticleBatch>(formats::read_all(*reader, inputs.front())));
}

FrameSource::FrameSource(NodeBatch particles, formats::SnapshotInfo info,
                         const SourceOptions& options)
    : options_(options), info_(std::move(info)) {
  adopt_snapshot(std::move(particles));
}

FrameSource::FrameSource(formats::ParticleColumns particles, std::shared_ptr<const void> keep_alive,
                         formats::SnapshotInfo info, const SourceOptions& options)
    : options_(options), info_(std::move(info)), keep_alive_(std::move(keep_alive)) {
  if (options_.tile || (options_.periodic && info_.box_size > 0.0))
    throw std::invalid_argument(
        "FrameSource: borrowed particles are not wrapped into a periodic box; copy them");
  borrowed_ = {particles};
  borrowed_bounds();
}

namespace {

// One pass over a batch's or borrowed columns' particles: the positions' bounds (to locate a
// periodic box), the supports' (camera fitting) and the largest support radius (tiling).
struct ParticleBounds {
  glm::dvec3 lo, hi, support_lo, support_hi;
  double reach = 0.0;
  void merge(const ParticleBounds& o) {
    lo = glm::min(lo, o.lo), hi = glm::max(hi, o.hi);
    support_lo = glm::min(support_lo, o.support_lo);
    support_hi = glm::max(support_hi, o.support_hi);
    reach = std::max(reach, o.reach);
  }
};

// Particles [i, i + n) into x, y, z, h: a batch's arrays, or columns read a block at a time
// (ColumnView::read: one type branch a block, not a value).
constexpr std::size_t kBoundsBlock = 256;
void read_block(const formats::ParticleBatch& b, std::size_t i, std::size_t n, double* x, double* y,
                double* z, double* h) {
  std::copy_n(&b.x[i], n, x), std::copy_n(&b.y[i], n, y), std::copy_n(&b.z[i], n, z);
  std::copy_n(&b.h[i], n, h);
}
void read_block(const formats::ParticleColumns& c, std::size_t i, std::size_t n, double* x,
                double* y, double* z, double* h) {
  c.x.read(i, n, x), c.y.read(i, n, y), c.z.read(i, n, z), c.h.read(i, n, h);
}

// Of particles that hold at least one.
template <class Particles>
ParticleBounds bounds_of(const Particles& b) {
  double x0, y0, z0, h0;
  read_block(b, 0, 1, &x0, &y0, &z0, &h0);
  const glm::dvec3 p0(x0, y0, z0);
  return tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, b.size(), 65536), ParticleBounds{p0, p0, p0, p0, 0.0},
      [&](const tbb::blocked_range<std::size_t>& r, ParticleBounds acc) {
        double x[kBoundsBlock], y[kBoundsBlock], z[kBoundsBlock], h[kBoundsBlock];
        for (std::size_t i = r.begin(); i < r.end(); i += kBoundsBlock) {
          const std::size_t n = std::min(kBoundsBlock, r.end() - i);
          read_block(b, i, n, x, y, z, h);
          for (std::size_t k = 0; k < n; ++k) {
            const glm::dvec3 p(x[k], y[k], z[k]);
            acc.lo = glm::min(acc.lo, p);
            acc.hi = glm::max(acc.hi, p);
            acc.support_lo = glm::min(acc.support_lo, p - 2.0 * h[k]);
            acc.support_hi = glm::max(acc.support_hi, p + 2.0 * h[k]);
            acc.reach = std::max(acc.reach, 2.0 * h[k]);
          }
        }
        return acc;
      },
      [](ParticleBounds a, const ParticleBounds& c) {
        a.merge(c);
        return a;
      });
}

}  // namespace

void FrameSource::borrowed_bounds() {
  std::optional<ParticleBounds> all;
  for (const formats::ParticleColumns& c : borrowed_) {
    if (c.size() == 0) continue;
    const ParticleBounds part = bounds_of(c);
    if (all)
      all->merge(part);
    else
      all = part;
  }
  if (!all) return;
  support_lo_ = all->support_lo, support_hi_ = all->support_hi;
  reach_ = all->reach;
}

void FrameSource::adopt_snapshot(NodeBatch particles) {
  snapshot_ = std::move(particles);
  const SourceOptions& o = options_;
  const formats::ParticleBatch& b = *snapshot_;
  if (b.size() > 0) {
    const ParticleBounds all = bounds_of(b);
    support_lo_ = all.support_lo, support_hi_ = all.support_hi;
    reach_ = all.reach;
    if (o.periodic && info_.box_size > 0.0) {
      box_ = locate_periodic_box(info_.box_size, all.lo, all.hi);
      const formats::ParticleBatch* one = &b;
      if (box_.enabled() && !o.tile)
        snapshot_images_ =
            std::make_shared<const formats::ParticleBatch>(periodic_images({&one, 1}, box_));
    }
  }
  check_tiling();
}

void FrameSource::check_tiling() const {
  if (options_.tile && !box_.enabled())
    throw std::invalid_argument(info_.files.empty() ? "--periodic tile: no periodic box"
                                                    : info_.files.front() +
                                                          ": --periodic tile: the input has no "
                                                          "periodic box (BoxSize) holding its "
                                                          "particles");
}

FrameSource::~FrameSource() = default;

std::uint64_t FrameSource::max_particles() const {
  const std::uint64_t memory = options_.frame_bytes / kRenderBytesPerParticle;
  return particle_budget_ > 0 ? std::min(memory, particle_budget_) : memory;
}

void FrameSource::support_bounds(glm::dvec3& lo, glm::dvec3& hi) const {
  lo = support_lo_;
  hi = support_hi_;
}

std::vector<std::uint32_t> FrameSource::cut(const ViewTransform& view, LodFrameStats& lod) const {
  lod.quality = fit_lod_quality(store_->nodes(), view, options_.quality, max_particles(), box_);
  lod.quality_asked = options_.quality;
  lod.memory_budget_bytes = options_.frame_bytes;
  lod.particle_budget = max_particles();
  lod.nodes_total = store_->nodes().size();
  LodCutStats st;
  std::vector<std::uint32_t> nodes = lod_cut(store_->nodes(), view, lod.quality, &st, box_);
  lod.nodes_visited = st.nodes_visited;
  lod.nodes_selected = st.nodes_selected;
  lod.nodes_culled = st.nodes_culled;
  lod.leaves_selected = st.leaves_selected;
  lod.particles_selected = st.particles_selected;
  return nodes;
}

FrameNodes FrameSource::serve(const std::vector<std::uint32_t>& nodes, Fidelity fidelity) {
  FrameNodes got =
      fidelity == Fidelity::Exact ? pager_->acquire(nodes) : pager_->acquire_resident(nodes);
  for (std::uint32_t n : got.skipped)
    std::fprintf(stderr,
                 "sphstream: warning: %s: node %u failed its checksum; rendered without it\n",
                 info_.files.front().c_str(), n);
  return got;
}

std::vector<glm::dvec3> FrameSource::box_copies(const ViewTransform& view) const {
  const double far = options_.tile_far > 0.0 ? options_.tile_far : 2.0 * box_.size;
  return visible_box_copies(box_, view, far, reach_);
}

// Copy v seen from `view` is the box seen from the camera moved by −v.
std::vector<ViewTransform> FrameSource::copy_views(const ViewTransform& view,
                                                   const std::vector<glm::dvec3>& copies) {
  std::vector<ViewTransform> views;
  for (const glm::dvec3& v : copies) {
    Camera cam = view.camera();
    cam.eye -= v;
    cam.look_at -= v;
    views.emplace_back(cam);
  }
  return views;
}

// The box's copies in view, each as its own cut (a copy farther away gets coarser nodes): the
// cut of copy v is the cut for the camera moved by −v, its particles shifted by +v.
SourceFrame FrameSource::acquire_tiled(const ViewTransform& view, Fidelity fidelity) {
  const auto t0 = Clock::now();
  SourceFrame f;
  const std::vector<glm::dvec3> copies = box_copies(view);
  f.box_copies = copies.size();
  if (!store_) {
    f.batches.assign(copies.size(), snapshot_);
    f.keys.assign(copies.size(), key(0));
    f.shifts = copies;
    f.particles = snapshot_->size() * copies.size();
    f.seconds = seconds_since(t0);
    return f;
  }
  const std::vector<ViewTransform> views = copy_views(view, copies);
  f.quality = fit_lod_quality(store_->nodes(), views, options_.quality, max_particles());
  std::vector<std::vector<std::uint32_t>> cuts;
  std::vector<std::uint32_t> all;
  std::uint64_t selected = 0;
  for (const auto& v : views) {
    LodCutStats st;
    cuts.push_back(lod_cut(store_->nodes(), v, f.quality, &st));
    selected += st.particles_selected;
    all.insert(all.end(), cuts.back().begin(), cuts.back().end());
  }
  std::sort(all.begin(), all.end());
  all.erase(std::unique(all.begin(), all.end()), all.end());
  std::vector<std::uint32_t> skipped;
  LodFrameStats lod;
  if (fidelity == Fidelity::Available) {
    // Stand-ins differ per copy (each cut is covered by its own resident ancestors), so each
    // copy is served on its own; the union's loads were requested by the first call.
    for (std::size_t c = 0; c < copies.size(); ++c) {
      const FrameNodes got = serve(cuts[c], fidelity);
      for (std::uint32_t n : got.nodes) {
        lod.displacement.add(store_->nodes()[n], view, copies[c]);
        coarse_values(store_->nodes()[n], n, f);
      }
      for (std::size_t k = 0; k < got.batches.size(); ++k) {
        f.batches.push_back(got.batches[k]);
        f.shifts.push_back(copies[c]);
        f.keys.push_back(key(got.nodes[k]));
      }
    }
  } else {
    const FrameNodes got = serve(all, fidelity);
    skipped = got.skipped;
    std::unordered_map<std::uint32_t, NodeBatch> by_node;
    for (std::size_t k = 0; k < got.nodes.size(); ++k) by_node[got.nodes[k]] = got.batches[k];
    for (std::size_t c = 0; c < copies.size(); ++c)
      for (std::uint32_t n : cuts[c]) {
        lod.displacement.add(store_->nodes()[n], view, copies[c]);
        coarse_values(store_->nodes()[n], n, f);
        f.batches.push_back(by_node.at(n));
        f.shifts.push_back(copies[c]);
        f.keys.push_back(key(n));
      }
  }
  for (const auto& b : f.batches) f.particles += b->size();
  lod.quality = f.quality;
  lod.quality_asked = options_.quality;
  lod.memory_budget_bytes = options_.frame_bytes;
  lod.particle_budget = max_particles();
  lod.nodes_total = store_->nodes().size();
  lod.box_copies = copies.size();
  lod.nodes_selected = all.size();
  lod.particles_selected = selected;
  lod.nodes_skipped = skipped;
  f.lod = lod;
  f.seconds = seconds_since(t0);
  return f;
}

SourceFrame FrameSource::acquire(const ViewTransform& view, Fidelity fidelity) {
  if (options_.tile) return acquire_tiled(view, fidelity);
  const auto t0 = Clock::now();
  SourceFrame f;
  f.box = box_;
  if (!borrowed_.empty()) {
    f.columns = borrowed_;
    for (std::size_t k = 0; k < borrowed_.size(); ++k) {
      f.particles += borrowed_[k].size();
      f.keys.push_back(key(std::uint32_t(k)));
    }
    f.seconds = seconds_since(t0);
    return f;
  }
  if (!store_) {
    f.batches = {snapshot_};
    f.keys = {key(0)};
    if (snapshot_images_) {
      f.batches.push_back(snapshot_images_);
      f.keys.push_back(key(1));
      f.periodic_images = snapshot_images_->size();
    }
    f.particles = snapshot_->size();
    f.seconds = seconds_since(t0);
    return f;
  }
  LodFrameStats lod;
  const std::vector<std::uint32_t> nodes = cut(view, lod);
  f.quality = lod.quality;
  const FrameNodes got = serve(nodes, fidelity);
  f.batches = got.batches;
  for (std::uint32_t n : got.nodes) {
    f.keys.push_back(key(n));
    lod.displacement.add(store_->nodes()[n], view);
    coarse_values(store_->nodes()[n], n, f);
  }
  f.particles = got.particles();
  if (box_.enabled()) {
    std::vector<const formats::ParticleBatch*> parts;
    for (const auto& b : f.batches) parts.push_back(b.get());
    auto images = std::make_shared<const formats::ParticleBatch>(periodic_images(parts, box_));
    f.periodic_images = images->size();
    f.batches.push_back(std::move(images));
    f.keys.push_back(one_frame_key());
  }
  lod.nodes_skipped = got.skipped;
  lod.paged = true;
  lod.hits = got.hits;
  lod.loaded = got.loaded;
  lod.missing = got.missing;
  lod.stand_ins = got.stand_ins;
  lod.dropped = got.dropped;
  lod.wait_seconds = got.wait_seconds;
  lod.nodes_served = got.nodes.size();
  f.lod = std::move(lod);
  f.seconds = seconds_since(t0);
  return f;
}

void FrameSource::coarse_values(const formats::NodeRecord& node, std::uint32_t id,
                                SourceFrame& f) const {
  if (node.leaf() || subtree_values_.empty() || !(subtree_values_[id][0] <= subtree_values_[id][1]))
    return;
  const auto [lo, hi] = subtree_values_[id];
  f.coarse_value_min = std::isnan(f.coarse_value_min) ? lo : std::min(f.coarse_value_min, lo);
  f.coarse_value_max = std::isnan(f.coarse_value_max) ? hi : std::max(f.coarse_value_max, hi);
}

void FrameSource::prefetch(const ViewTransform& view) {
  if (!store_) return;
  if (options_.tile) {  // every copy's cut at the quality asked (the budget is fitted per frame)
    for (const ViewTransform& v : copy_views(view, box_copies(view)))
      pager_->request(lod_cut(store_->nodes(), v, options_.quality));
    return;
  }
  LodFrameStats lod;
  pager_->request(cut(view, lod));
}

void FrameSource::wait_idle() {
  if (pager_) pager_->wait_idle();
}

std::optional<PagerStats> FrameSource::pager_stats() const {
  if (!pager_) return std::nullopt;
  return pager_->stats();
}

}  // namespace sphstream::runtime
