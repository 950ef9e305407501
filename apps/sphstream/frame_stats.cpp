// Frame and pager figures as JSON (frame_stats.h).
#include "apps/sphstream/frame_stats.h"

namespace sphstream::app {

nlohmann::json lod_json(const runtime::LodFrameStats& lod) {
  nlohmann::json j = {{"quality", lod.quality},
                      {"quality_asked", lod.quality_asked},
                      {"memory_budget_bytes", lod.memory_budget_bytes},
                      {"particle_budget", lod.particle_budget},
                      {"nodes_selected", lod.nodes_selected},
                      {"particles_selected", lod.particles_selected},
                      {"nodes_skipped", lod.nodes_skipped},
                      {"displacement_px_rms", lod.displacement.rms()},
                      {"displacement_px_max", lod.displacement.max_delta},
                      {"coarse_mass_fraction", lod.displacement.coarse_fraction()}};
  if (lod.box_copies > 0) {
    j["box_copies"] = lod.box_copies;
    return j;
  }
  j["nodes_total"] = lod.nodes_total;
  j["nodes_visited"] = lod.nodes_visited;
  j["nodes_culled"] = lod.nodes_culled;
  j["leaves_selected"] = lod.leaves_selected;
  if (lod.paged)
    j["pager"] = {{"hits", lod.hits},
                  {"loaded", lod.loaded},
                  {"missing", lod.missing},
                  {"stand_ins", lod.stand_ins},
                  {"dropped", lod.dropped},
                  {"wait_seconds", lod.wait_seconds},
                  {"nodes_served", lod.nodes_served}};
  return j;
}

nlohmann::json pager_json(const runtime::FrameSource& source) {
  const auto s = source.pager_stats();
  if (!s) return nullptr;
  return {{"nodes_read", s->nodes_read},
          {"bytes_decoded", s->bytes_decoded},
          {"evictions", s->evictions},
          {"cache_bytes", s->cache_bytes},
          {"cache_capacity_bytes", source.cache_capacity()},
          {"cache_nodes", s->cache_nodes},
          {"resident_nodes", s->resident_nodes},
          {"resident_bytes", s->resident_bytes_used}};
}

nlohmann::json error_estimate_json(const runtime::FrameResult& f,
                                   const runtime::SourceFrame& source) {
  nlohmann::json e = {{"cut_displacement_px_rms", nullptr},
                      {"cut_displacement_px_max", nullptr},
                      {"coarse_mass_fraction", nullptr},
                      {"lod_2d_rel_l2", nullptr}};
  if (source.lod) {
    e["cut_displacement_px_rms"] = source.lod->displacement.rms();
    e["cut_displacement_px_max"] = source.lod->displacement.max_delta;
    e["coarse_mass_fraction"] = source.lod->displacement.coarse_fraction();
  }
  const auto& extra = f.render.stats.extra;
  if (const auto l = extra.find("lod_error_estimate"); l != extra.end()) e["lod_2d_rel_l2"] = *l;
  return e;
}

nlohmann::json frame_stats(const runtime::FrameResult& f, const runtime::SourceFrame& source,
                           const runtime::ViewTransform& view) {
  nlohmann::json stats = f.render.stats.to_json();
  if (source.lod) stats["lod"] = lod_json(*source.lod);
  stats["stage_seconds"]["read"] = source.seconds;
  stats["stage_seconds"]["view_transform"] = f.view_seconds;
  stats["particles_read"] = source.particles;
  if (source.box_copies > 0)
    stats["periodic"] = {{"tiled", true}, {"box_copies", source.box_copies}};
  if (source.box.enabled())
    stats["periodic"] = {{"box_size", source.box.size},
                         {"box_lo", {source.box.lo.x, source.box.lo.y, source.box.lo.z}},
                         {"images", source.periodic_images}};
  const runtime::Camera& cam = view.camera();
  stats["camera"] = {{"eye", {cam.eye.x, cam.eye.y, cam.eye.z}},
                     {"look_at", {cam.look_at.x, cam.look_at.y, cam.look_at.z}},
                     {"up", {cam.up.x, cam.up.y, cam.up.z}},
                     {"fov_y_deg", cam.fov_y_deg},
                     {"width", cam.width},
                     {"height", cam.height},
                     {"near", f.depth.z_near},
                     {"far", f.depth.z_far}};
  stats["mode"] = runtime::mode_name(f.resolved.mode);
  stats["kernel"] = runtime::kernel_name(f.resolved.kernel);
  if (f.resolved.mode == runtime::RenderMode::Column) {  // the range the image's colours span
    const auto lo_hi =
        runtime::column_colour_range(f.render.image, f.resolved.range_min, f.resolved.range_max);
    stats["tf_range"] = {lo_hi[0], lo_hi[1]};
  } else {
    stats["tf_range"] = {f.resolved.range_min, f.resolved.range_max};
  }
  if (f.resolved.mode != runtime::RenderMode::Column) {
    stats["tf"] = f.resolved.tf;  // "auto" resolved
    stats["absorption"] = f.resolved.absorption;
    stats["emission"] = f.resolved.emission;
    stats["coverage"] = f.resolved.coverage;
  }
  return stats;
}

}  // namespace sphstream::app
