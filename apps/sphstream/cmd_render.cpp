// `sphstream render`: one frame of a snapshot, through the GL renderer or the CPU reference.
// The pipeline is: read → camera-relative ViewParticles → depth range → renderer → outputs, each
// stage timed for --stats. Every output goes through a temporary name, so bad input (reported as
// formats::InputError before anything is written) leaves nothing at the output paths.
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "apps/sphstream/commands.h"
#include "formats/atomic_file.h"
#include "formats/snapshot_reader.h"
#include "preprocess/memory_budget.h"
#include "runtime/core/lod_cut.h"
#include "runtime/core/renderer.h"
#include "runtime/gl/gl_renderer.h"
#include "runtime/reference/reference_renderer.h"

namespace sphstream::app {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

struct RenderOptions {
  std::vector<std::string> inputs;
  std::string output, raw, stats;
  std::string mode = "column", kernel = "m4", backend = "gl", field = "density", tf = "viridis";
  int width = 512, height = 512, particle_type = 0;
  std::vector<double> eye, look_at, up{0.0, 1.0, 0.0}, iso, range;
  double fov = 45.0, z_near = 0.0, z_far = 0.0, quality = 1.0;
  std::string memory;  // LOD store input: budget for the frame's particles ("" = half the RAM)
  bool normalize = false, log_scale = false, skip_bad_nodes = false;
  runtime::RenderSettings settings;
};

glm::dvec3 to_vec3(const std::vector<double>& v) { return {v[0], v[1], v[2]}; }

// Peak host bytes per particle handed to a renderer, measured (peak RSS over particles) on LOD
// cuts of 5e6-7.5e7 particles: the decoded nodes are freed after the view transform, what stays
// is ViewParticles (40-48 B) and the backend's per-particle staging (column: footprints and
// splats ~90 B; volume modes: slab lists of similar size).
constexpr std::uint64_t kRenderBytesPerParticle = 160;

std::uint64_t physical_memory() {
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGE_SIZE);
  return pages > 0 && page > 0 ? std::uint64_t(pages) * std::uint64_t(page)
                               : std::uint64_t(8) << 30;
}

// Bounds of the particles' supports.
void support_bounds(const formats::ParticleBatch& b, glm::dvec3& lo, glm::dvec3& hi) {
  lo = glm::dvec3(b.x[0], b.y[0], b.z[0]);
  hi = lo;
  for (std::size_t i = 0; i < b.size(); ++i) {
    const glm::dvec3 p(b.x[i], b.y[i], b.z[i]);
    lo = glm::min(lo, p - 2.0 * b.h[i]);
    hi = glm::max(hi, p + 2.0 * b.h[i]);
  }
}

// Without --eye/--look-at the camera looks at the centre of the data's bounding box [lo, hi]
// from +z, far enough for the box's bounding sphere to fill the vertical field of view.
void fit_camera(const glm::dvec3& lo, const glm::dvec3& hi, runtime::Camera& cam, bool have_eye,
                bool have_look) {
  if (have_eye && have_look) return;
  const glm::dvec3 centre = 0.5 * (lo + hi);
  if (!have_look) cam.look_at = centre;
  if (!have_eye) {
    const double radius = 0.5 * glm::length(hi - lo);
    const double dist = radius / std::sin(0.5 * cam.fov_y_deg * M_PI / 180.0);
    cam.eye = cam.look_at + glm::dvec3(0.0, 0.0, dist);
  }
}

void write_json(const std::string& path, const nlohmann::json& j) {
  formats::AtomicFile file(path);
  {
    std::ofstream out(file.temp_path());
    out << j.dump(2) << "\n";
    if (!out) throw std::runtime_error(path + ": write failed");
  }
  file.commit();
}

void run_render(RenderOptions& o) {
  auto& s = o.settings;
  s.mode = runtime::parse_mode(o.mode);
  s.kernel = runtime::parse_kernel(o.kernel);
  s.field = {o.field, o.normalize};
  s.tf = o.tf;
  s.log_scale = o.log_scale;
  s.iso_values = o.iso;
  if (!o.range.empty()) {
    if (o.range.size() != 2) throw std::invalid_argument("--range takes LO,HI");
    s.range_min = o.range[0];
    s.range_max = o.range[1];
  }
  if ((s.mode == runtime::RenderMode::Iso || s.mode == runtime::RenderMode::Mixed) &&
      s.iso_values.empty())
    throw std::invalid_argument("--mode " + o.mode + " needs --iso V1[,V2...]");
  if (o.backend != "gl" && o.backend != "reference")
    throw std::invalid_argument("--backend must be gl or reference");

  nlohmann::json stats;
  const auto t_start = Clock::now();
  const auto t_read = t_start;
  const bool is_density = o.field == "density" || o.field == "Density";
  runtime::Camera cam;
  cam.width = o.width;
  cam.height = o.height;
  cam.fov_y_deg = o.fov;
  if (!o.eye.empty()) cam.eye = to_vec3(o.eye);
  if (!o.look_at.empty()) cam.look_at = to_vec3(o.look_at);
  cam.up = to_vec3(o.up);
  cam.z_near = o.z_near;
  cam.z_far = o.z_far;

  formats::SnapshotInfo info;
  std::vector<formats::ParticleBatch> parts;
  std::optional<runtime::ViewTransform> view_opt;
  if (o.inputs.size() == 1 && runtime::is_store_file(o.inputs[0])) {
    // A LOD store: only the nodes of the cut for this camera leave the disk.
    const formats::StoreReader store(o.inputs[0]);
    const auto& hd = store.header();
    const double pad = store.nodes().empty() ? 0.0 : 2.0 * store.nodes()[0].scale;
    fit_camera(glm::dvec3(hd.data_lo[0], hd.data_lo[1], hd.data_lo[2]) - pad,
               glm::dvec3(hd.data_hi[0], hd.data_hi[1], hd.data_hi[2]) + pad, cam, !o.eye.empty(),
               !o.look_at.empty());
    view_opt.emplace(cam);
    std::vector<std::string> columns{"position", "SmoothingLength", "Masses"};
    if (store.column_index("Density") >= 0) columns.push_back("Density");
    if (!is_density) columns.push_back(o.field);
    const std::uint64_t budget =
        o.memory.empty() ? physical_memory() / 2 : preprocess::parse_size(o.memory);
    const std::uint64_t max_particles = budget / kRenderBytesPerParticle;
    const double quality =
        runtime::fit_lod_quality(store.nodes(), *view_opt, o.quality, max_particles);
    runtime::LodCutStats cut;
    parts = runtime::load_lod_cut(store, *view_opt, quality, columns, o.skip_bad_nodes, &cut);
    if (quality != o.quality)
      std::fprintf(stderr,
                   "sphstream: note: the cut at --quality %g needs more than the %s memory budget "
                   "(about %llu bytes per particle); rendering at --quality %.3g: %llu "
                   "particles\n",
                   o.quality, o.memory.empty() ? "default (half the RAM)" : o.memory.c_str(),
                   static_cast<unsigned long long>(kRenderBytesPerParticle), quality,
                   static_cast<unsigned long long>(cut.particles_selected));
    for (std::uint32_t n : cut.skipped_nodes)
      std::fprintf(stderr,
                   "sphstream: warning: %s: node %u failed its checksum; rendered without it\n",
                   o.inputs[0].c_str(), n);
    info.files = o.inputs;
    info.format = "sphstream-store";
    info.hsml_convention = hd.smoothing_length;
    stats["lod"] = {{"quality", quality},
                    {"quality_asked", o.quality},
                    {"memory_budget_bytes", budget},
                    {"nodes_total", store.nodes().size()},
                    {"nodes_visited", cut.nodes_visited},
                    {"nodes_selected", cut.nodes_selected},
                    {"nodes_culled", cut.nodes_culled},
                    {"leaves_selected", cut.leaves_selected},
                    {"particles_selected", cut.particles_selected},
                    {"nodes_skipped", cut.skipped_nodes}};
  } else {
    formats::ReadOptions read_options;
    read_options.particle_type = o.particle_type;
    if (!is_density) read_options.fields = {o.field};
    const formats::ParticleBatch& batch =
        parts.emplace_back(formats::read_snapshot(o.inputs, read_options, &info));
    if (batch.size() > 0) {
      glm::dvec3 lo, hi;
      support_bounds(batch, lo, hi);
      fit_camera(lo, hi, cam, !o.eye.empty(), !o.look_at.empty());
    }
    view_opt.emplace(cam);
  }
  const runtime::ViewTransform& view = *view_opt;
  const double read_seconds = seconds_since(t_read);

  const auto t_view = Clock::now();
  const runtime::ViewParticles particles =
      runtime::make_view_particles(parts, view, s.field, o.inputs.front());
  std::uint64_t particles_read = 0;
  for (const auto& p : parts) particles_read += p.size();
  parts = {};  // the renderer needs the view-space copy only
  runtime::DepthRange depth = runtime::fit_depth_range(particles);
  if (o.z_near > 0.0) depth.z_near = o.z_near;
  if (o.z_far > 0.0) depth.z_far = o.z_far;
  if ((o.z_near > 0.0 || o.z_far > 0.0) && !(depth.z_far > depth.z_near))
    throw std::invalid_argument("--near must be smaller than --far");
  if (o.z_near > 0.0 && o.z_far > 0.0) depth.empty = particles.size() == 0;
  const double view_seconds = seconds_since(t_view);
  const runtime::RenderSettings resolved = runtime::resolve_settings(s, particles, depth);

  std::unique_ptr<runtime::Renderer> renderer;
  if (o.backend == "gl")
    renderer = std::make_unique<runtime::gl::GlRenderer>();
  else
    renderer = std::make_unique<runtime::ReferenceRenderer>();
  const runtime::RenderResult result = renderer->render({view, particles, depth, resolved});

  const auto t_write = Clock::now();
  if (!o.output.empty()) runtime::write_png(o.output, result.image);
  if (!o.raw.empty()) runtime::write_npy(o.raw, result.image);
  const double write_seconds = seconds_since(t_write);

  const nlohmann::json lod = stats["lod"];
  stats = result.stats.to_json();
  if (!lod.is_null()) stats["lod"] = lod;
  stats["stage_seconds"]["read"] = read_seconds;
  stats["stage_seconds"]["view_transform"] = view_seconds;
  stats["stage_seconds"]["write"] = write_seconds;
  stats["particles_read"] = particles_read;
  stats["input"] = {
      {"files", info.files}, {"format", info.format}, {"hsml_convention", info.hsml_convention}};
  stats["camera"] = {{"eye", {cam.eye.x, cam.eye.y, cam.eye.z}},
                     {"look_at", {cam.look_at.x, cam.look_at.y, cam.look_at.z}},
                     {"fov_y_deg", cam.fov_y_deg},
                     {"width", cam.width},
                     {"height", cam.height},
                     {"near", depth.z_near},
                     {"far", depth.z_far}};
  stats["mode"] = runtime::mode_name(s.mode);
  stats["kernel"] = runtime::kernel_name(s.kernel);
  stats["tf_range"] = {resolved.range_min, resolved.range_max};
  if (!o.stats.empty()) write_json(o.stats, stats);

  const double total = seconds_since(t_start);
  std::printf("rendered %s, %llu particles (%llu in view), %dx%d %s via %s in %.3f s%s%s\n",
              info.files.empty() ? o.inputs.front().c_str() : info.files.front().c_str(),
              (unsigned long long)particles_read, (unsigned long long)particles.size(), o.width,
              o.height, o.mode.c_str(), o.backend.c_str(), total, o.output.empty() ? "" : " -> ",
              o.output.c_str());
}

}  // namespace

void add_render_command(CLI::App& app) {
  auto o = std::make_shared<RenderOptions>();
  CLI::App* c = app.add_subcommand("render", "Render one frame of an SPH snapshot");
  c->add_option("inputs", o->inputs,
                "Snapshot file, or all parts of a multi-file snapshot (GADGET/SWIFT/EAGLE HDF5, "
                "GADGET binary 1/2, sphstream raw), or a LOD store made by `sphstream preprocess`")
      ->required();
  c->add_option("-o,--output", o->output, "PNG image to write");
  c->add_option("--raw", o->raw,
                "Write the mode's scalar image as float32 .npy: (H,W) column density, or (H,W,4) "
                "RGBA for dvr/iso/mixed; row 0 = top");
  c->add_option("--stats", o->stats,
                "Write JSON statistics (time per stage, counts, grid, GPU bytes)");
  c->add_option("--mode", o->mode, "column | dvr | iso | mixed")
      ->check(CLI::IsMember({"column", "dvr", "iso", "mixed"}))
      ->capture_default_str();
  c->add_option("--width", o->width, "Image width in pixels")
      ->check(CLI::Range(1, 16384))
      ->capture_default_str();
  c->add_option("--height", o->height, "Image height in pixels")
      ->check(CLI::Range(1, 16384))
      ->capture_default_str();
  c->add_option("--eye", o->eye, "Camera position X,Y,Z (default: fitted to the data)")
      ->delimiter(',')
      ->expected(3);
  c->add_option("--look-at", o->look_at, "Point the camera looks at X,Y,Z (default: data centre)")
      ->delimiter(',')
      ->expected(3);
  c->add_option("--up", o->up, "Camera up vector X,Y,Z")
      ->delimiter(',')
      ->expected(3)
      ->capture_default_str();
  c->add_option("--fov", o->fov, "Vertical field of view in degrees")->capture_default_str();
  c->add_option("--near", o->z_near,
                "Near depth (default: fitted so nothing in front of the camera is lost)");
  c->add_option("--far", o->z_far, "Far depth (default: fitted to the data in view)");
  c->add_option("--quality", o->quality,
                "LOD store input: refine a node while its scale exceeds quality x the pixel size "
                "at its nearest depth (smaller = finer; -> 0 renders every original particle)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  c->add_option("--memory", o->memory,
                "LOD store input: host memory for the frame's particles (like 2G; default half "
                "the RAM). A cut that needs more is rendered at the finest --quality that fits, "
                "and says so")
      ->capture_default_str();
  c->add_flag("--skip-bad-nodes", o->skip_bad_nodes,
              "LOD store input: render without nodes whose payload fails its checksum (warned "
              "on stderr) instead of refusing");
  c->add_option("--type", o->particle_type, "GADGET particle type to read")->capture_default_str();
  c->add_option("--field", o->field,
                "Field to render: density, or a dataset name such as InternalEnergy")
      ->capture_default_str();
  c->add_flag("--normalize", o->normalize,
              "Shepard-normalised interpolation (default: raw SPH sum)");
  c->add_option("--kernel", o->kernel, "m4 | wendland2")->capture_default_str();
  c->add_option("--tf", o->tf,
                "Transfer function: a colormap name (viridis, magma, inferno, plasma, "
                "cividis, gray, hot, coolwarm) or a JSON file")
      ->capture_default_str();
  c->add_flag("--log", o->log_scale, "Map the field to the transfer function logarithmically");
  c->add_option("--range", o->range,
                "Field range LO,HI mapped onto the transfer function "
                "(default: the particles' values in view)")
      ->delimiter(',');
  c->add_option("--emission", o->settings.emission,
                "Emission per unit length at opacity 1 (default: equal to the absorption)");
  c->add_option("--absorption", o->settings.absorption,
                "Absorption per unit length at opacity 1 (default 4/(far-near))");
  c->add_option("--iso", o->iso, "Iso-values V1,V2,... (iso, mixed)")->delimiter(',');
  c->add_option("--iso-opacity", o->settings.iso_opacity, "Opacity of each iso-surface")
      ->capture_default_str();
  c->add_option("--min-h-cells", o->settings.min_h_cells,
                "Widen smoothing lengths to at least this many cells (mass-conserving; 0 = off)")
      ->capture_default_str();
  c->add_option("--slab", o->settings.slab_slices, "Perspective-grid slices per slab")
      ->check(CLI::Range(2, 2048))
      ->capture_default_str();
  c->add_option("--splat-max-radius", o->settings.splat_max_radius_px,
                "Column mode: particles wider than this many pixels are splatted into a coarser "
                "image level and upsampled (0 = off)")
      ->capture_default_str();
  c->add_option("--resample-max-radius", o->settings.resample_max_radius_cells,
                "dvr/iso/mixed: particles wider than this many grid cells are resampled into a "
                "coarser level of the perspective grid and interpolated (0 = off, exact)")
      ->capture_default_str();
  c->add_option("--min-transmittance", o->settings.min_transmittance,
                "Early ray termination threshold")
      ->capture_default_str();
  c->add_option("--backend", o->backend, "gl | reference (the exact double-precision CPU renderer)")
      ->check(CLI::IsMember({"gl", "reference"}))
      ->capture_default_str();
  c->callback([o] { run_render(*o); });
}

}  // namespace sphstream::app
