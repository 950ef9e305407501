#include "apps/sphstream/frame_source.h"

#include <algorithm>
#include <cstdio>
#include <stdexcept>
#include <unordered_map>

#include "apps/sphstream/render_options.h"
#include "formats/input_error.h"
#include "runtime/core/lod_cut.h"

namespace sphstream::app {
namespace {

bool is_density(const std::string& field) { return field == "density" || field == "Density"; }

}  // namespace

FrameSource::FrameSource(const std::vector<std::string>& inputs, const SourceOptions& o)
    : options_(o) {
  if (inputs.size() == 1 && runtime::is_store_file(inputs[0])) {
    store_ = std::make_unique<formats::StoreReader>(inputs[0]);
    runtime::PagerOptions po;
    po.columns = {"position", "SmoothingLength", "Masses"};
    if (store_->column_index("Density") >= 0) po.columns.push_back("Density");
    if (!is_density(o.field)) {
      if (store_->column_index(o.field) < 0)
        throw formats::InputError(
            inputs[0], o.field, -1,
            "not in this store (`preprocess --fields " + o.field + "` keeps it)");
      po.columns.push_back(o.field);
    }
    po.cache_bytes = o.cache_bytes;
    po.resident_bytes = o.resident_bytes;
    po.skip_bad = o.skip_bad;
    pager_ = std::make_unique<runtime::Pager>(*store_, po);
    info_.files = inputs;
    info_.format = "sphstream-store";
    info_.hsml_convention = store_->header().smoothing_length;
    info_.count = store_->header().particle_count;
    info_.box_size = store_->header().box_size;
    const auto& hd = store_->header();
    if (o.periodic)
      box_ = runtime::locate_periodic_box(hd.box_size,
                                          glm::dvec3(hd.data_lo[0], hd.data_lo[1], hd.data_lo[2]),
                                          glm::dvec3(hd.data_hi[0], hd.data_hi[1], hd.data_hi[2]));
    // The root's scale bounds every smoothing length in the store.
    reach_ = store_->nodes().empty() ? 0.0 : 2.0 * store_->nodes()[0].scale;
    support_lo_ = glm::dvec3(hd.data_lo[0], hd.data_lo[1], hd.data_lo[2]) - reach_;
    support_hi_ = glm::dvec3(hd.data_hi[0], hd.data_hi[1], hd.data_hi[2]) + reach_;
    check_tiling();
    return;
  }
  formats::ReadOptions read_options;
  read_options.particle_type = o.particle_type;
  if (!is_density(o.field)) read_options.fields = {o.field};
  snapshot_ = std::make_shared<const formats::ParticleBatch>(
      formats::read_snapshot(inputs, read_options, &info_));
  // One pass: the positions' bounds (to locate a periodic box), the supports' (camera fitting)
  // and the largest support radius (tiling).
  const formats::ParticleBatch& b = *snapshot_;
  glm::dvec3 lo(0.0), hi(0.0);
  if (b.size() > 0) lo = hi = support_lo_ = support_hi_ = glm::dvec3(b.x[0], b.y[0], b.z[0]);
  for (std::size_t i = 0; i < b.size(); ++i) {
    const glm::dvec3 p(b.x[i], b.y[i], b.z[i]);
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
    support_lo_ = glm::min(support_lo_, p - 2.0 * b.h[i]);
    support_hi_ = glm::max(support_hi_, p + 2.0 * b.h[i]);
    reach_ = std::max(reach_, 2.0 * b.h[i]);
  }
  if (o.periodic && info_.box_size > 0.0 && b.size() > 0) {
    box_ = runtime::locate_periodic_box(info_.box_size, lo, hi);
    const formats::ParticleBatch* one = &b;
    if (box_.enabled() && !o.tile)
      snapshot_images_ =
          std::make_shared<const formats::ParticleBatch>(runtime::periodic_images({&one, 1}, box_));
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

void FrameSource::support_bounds(glm::dvec3& lo, glm::dvec3& hi) const {
  lo = support_lo_;
  hi = support_hi_;
}

std::vector<std::uint32_t> FrameSource::cut(const runtime::ViewTransform& view, double* quality,
                                            nlohmann::json* lod) const {
  const std::uint64_t max_particles = options_.frame_bytes / kRenderBytesPerParticle;
  *quality = runtime::fit_lod_quality(store_->nodes(), view, options_.quality, max_particles, box_);
  runtime::LodCutStats st;
  std::vector<std::uint32_t> nodes = runtime::lod_cut(store_->nodes(), view, *quality, &st, box_);
  if (lod)
    *lod = {{"quality", *quality},
            {"quality_asked", options_.quality},
            {"memory_budget_bytes", options_.frame_bytes},
            {"nodes_total", store_->nodes().size()},
            {"nodes_visited", st.nodes_visited},
            {"nodes_selected", st.nodes_selected},
            {"nodes_culled", st.nodes_culled},
            {"leaves_selected", st.leaves_selected},
            {"particles_selected", st.particles_selected}};
  return nodes;
}

runtime::FrameNodes FrameSource::serve(const std::vector<std::uint32_t>& nodes, bool exact) {
  runtime::FrameNodes got = exact ? pager_->acquire(nodes) : pager_->acquire_resident(nodes);
  for (std::uint32_t n : got.skipped)
    std::fprintf(stderr,
                 "sphstream: warning: %s: node %u failed its checksum; rendered without it\n",
                 info_.files.front().c_str(), n);
  return got;
}

std::vector<glm::dvec3> FrameSource::box_copies(const runtime::ViewTransform& view) const {
  const double far = options_.tile_far > 0.0 ? options_.tile_far : 2.0 * box_.size;
  return runtime::visible_box_copies(box_, view, far, reach_);
}

// Copy v seen from `view` is the box seen from the camera moved by −v.
std::vector<runtime::ViewTransform> FrameSource::copy_views(const runtime::ViewTransform& view,
                                                            const std::vector<glm::dvec3>& copies) {
  std::vector<runtime::ViewTransform> views;
  for (const glm::dvec3& v : copies) {
    runtime::Camera cam = view.camera();
    cam.eye -= v;
    cam.look_at -= v;
    views.emplace_back(cam);
  }
  return views;
}

// The box's copies in view, each as its own cut (a copy farther away gets coarser nodes): the
// cut of copy v is the cut for the camera moved by −v, its particles shifted by +v.
SourceFrame FrameSource::acquire_tiled(const runtime::ViewTransform& view, bool exact) {
  const auto t0 = Clock::now();
  SourceFrame f;
  const std::vector<glm::dvec3> copies = box_copies(view);
  f.box_copies = copies.size();
  if (!store_) {
    f.batches.assign(copies.size(), snapshot_);
    f.shifts = copies;
    f.particles = snapshot_->size() * copies.size();
    f.seconds = seconds_since(t0);
    return f;
  }
  const std::vector<runtime::ViewTransform> views = copy_views(view, copies);
  const std::uint64_t max_particles = options_.frame_bytes / kRenderBytesPerParticle;
  f.quality = runtime::fit_lod_quality(store_->nodes(), views, options_.quality, max_particles);
  std::vector<std::vector<std::uint32_t>> cuts;
  std::vector<std::uint32_t> all;
  std::uint64_t selected = 0;
  for (const auto& v : views) {
    runtime::LodCutStats st;
    cuts.push_back(runtime::lod_cut(store_->nodes(), v, f.quality, &st));
    selected += st.particles_selected;
    all.insert(all.end(), cuts.back().begin(), cuts.back().end());
  }
  std::sort(all.begin(), all.end());
  all.erase(std::unique(all.begin(), all.end()), all.end());
  std::vector<std::uint32_t> skipped;
  if (!exact) {
    // Stand-ins differ per copy (each cut is covered by its own resident ancestors), so each
    // copy is served on its own; the union's loads were requested by the first call.
    for (std::size_t c = 0; c < copies.size(); ++c) {
      const runtime::FrameNodes got = serve(cuts[c], false);
      for (const auto& b : got.batches) f.batches.push_back(b), f.shifts.push_back(copies[c]);
    }
  } else {
    const runtime::FrameNodes got = serve(all, true);
    skipped = got.skipped;
    std::unordered_map<std::uint32_t, runtime::NodeBatch> by_node;
    for (std::size_t k = 0; k < got.nodes.size(); ++k) by_node[got.nodes[k]] = got.batches[k];
    for (std::size_t c = 0; c < copies.size(); ++c)
      for (std::uint32_t n : cuts[c])
        f.batches.push_back(by_node.at(n)), f.shifts.push_back(copies[c]);
  }
  for (const auto& b : f.batches) f.particles += b->size();
  f.lod = {{"quality", f.quality},
           {"quality_asked", options_.quality},
           {"memory_budget_bytes", options_.frame_bytes},
           {"box_copies", copies.size()},
           {"nodes_selected", all.size()},
           {"particles_selected", selected},
           {"nodes_skipped", skipped}};
  f.seconds = seconds_since(t0);
  return f;
}

SourceFrame FrameSource::acquire(const runtime::ViewTransform& view, bool exact) {
  if (options_.tile) return acquire_tiled(view, exact);
  const auto t0 = Clock::now();
  SourceFrame f;
  f.box = box_;
  if (!store_) {
    f.batches = {snapshot_};
    if (snapshot_images_) {
      f.batches.push_back(snapshot_images_);
      f.periodic_images = snapshot_images_->size();
    }
    f.particles = snapshot_->size();
    f.seconds = seconds_since(t0);
    return f;
  }
  const std::vector<std::uint32_t> nodes = cut(view, &f.quality, &f.lod);
  const runtime::FrameNodes got = serve(nodes, exact);
  f.batches = got.batches;
  f.particles = got.particles();
  if (box_.enabled()) {
    std::vector<const formats::ParticleBatch*> parts;
    for (const auto& b : f.batches) parts.push_back(b.get());
    auto images =
        std::make_shared<const formats::ParticleBatch>(runtime::periodic_images(parts, box_));
    f.periodic_images = images->size();
    f.batches.push_back(std::move(images));
  }
  f.lod["nodes_skipped"] = got.skipped;
  f.lod["pager"] = {{"hits", got.hits},
                    {"loaded", got.loaded},
                    {"missing", got.missing},
                    {"stand_ins", got.stand_ins},
                    {"dropped", got.dropped},
                    {"wait_seconds", got.wait_seconds},
                    {"nodes_served", got.nodes.size()}};
  f.seconds = seconds_since(t0);
  return f;
}

void FrameSource::prefetch(const runtime::ViewTransform& view) {
  if (!store_) return;
  if (options_.tile) {  // every copy's cut at the quality asked (the budget is fitted per frame)
    const double far = options_.tile_far > 0.0 ? options_.tile_far : 2.0 * box_.size;
    for (const glm::dvec3& v : runtime::visible_box_copies(box_, view, far, reach_)) {
      runtime::Camera cam = view.camera();
      cam.eye -= v;
      cam.look_at -= v;
      pager_->request(
          runtime::lod_cut(store_->nodes(), runtime::ViewTransform(cam), options_.quality));
    }
    return;
  }
  double quality;
  const std::vector<std::uint32_t> nodes = cut(view, &quality, nullptr);
  pager_->request(nodes);
}

void FrameSource::wait_idle() {
  if (pager_) pager_->wait_idle();
}

nlohmann::json FrameSource::pager_json() const {
  if (!pager_) return nullptr;
  const runtime::PagerStats s = pager_->stats();
  return {{"nodes_read", s.nodes_read},
          {"bytes_decoded", s.bytes_decoded},
          {"evictions", s.evictions},
          {"cache_bytes", s.cache_bytes},
          {"cache_capacity_bytes", options_.cache_bytes},
          {"cache_nodes", s.cache_nodes},
          {"resident_nodes", s.resident_nodes},
          {"resident_bytes", s.resident_bytes_used}};
}

}  // namespace sphstream::app
