#include "apps/sphstream/render_options.h"

#include <unistd.h>

#include <cmath>
#include <fstream>
#include <stdexcept>

#include "apps/sphstream/option_checks.h"
#include "formats/atomic_file.h"
#include "formats/input_error.h"
#include "preprocess/memory_budget.h"
#include "runtime/stream/look.h"

namespace sphstream::app {

void add_input_options(CLI::App* c, RenderOptions& o) {
  c->add_option("inputs", o.inputs,
                "Snapshot file, or all parts of a multi-file snapshot (GADGET/SWIFT/EAGLE HDF5, "
                "GADGET binary 1/2, sphstream raw), or a LOD store made by `sphstream preprocess`")
      ->required();
  c->add_option("--periodic", o.periodic,
                "auto: when the input's BoxSize describes a periodic box holding the particles "
                "([0,L)^3 or [-L/2,L/2)^3), kernels wrap around its faces and nothing outside "
                "it is drawn; tile: the box's periodic copies fill space (a camera inside a "
                "cosmological volume sees its continuation, up to --far or 2 box sides); off: "
                "positions as they are")
      ->check(CLI::IsMember({"auto", "tile", "off"}))
      ->capture_default_str();
  c->add_option("--type", o.particle_type, "GADGET particle type to read")->capture_default_str();
  c->add_option("--quality", o.quality,
                "LOD store input: refine a node while its scale exceeds quality x the pixel size "
                "at its nearest depth (smaller = finer; -> 0 renders every original particle)")
      ->check(at_least(0.0))
      ->capture_default_str();
  c->add_option("--memory", o.memory,
                "LOD store input: host memory for the frame's particles (like 2G; default half "
                "the RAM). A cut that needs more is rendered at the finest --quality that fits, "
                "and says so")
      ->capture_default_str();
  c->add_flag("--skip-bad-nodes", o.skip_bad_nodes,
              "LOD store input: render without nodes whose payload fails its checksum (warned "
              "on stderr) instead of refusing");
}

void add_look_options(CLI::App* c, RenderOptions& o) {
  c->add_option("--stats", o.stats,
                "Write JSON statistics (time per stage, counts, grid, GPU bytes)");
  c->add_flag("--force", o.force,
              "Replace existing output files that are not of the kind written (an input is "
              "never replaced)");
  c->add_option("--mode", o.mode, "column | dvr | iso | mixed")
      ->check(CLI::IsMember({"column", "dvr", "iso", "mixed"}))
      ->capture_default_str();
  c->add_option("--width", o.width, "Image width in pixels")
      ->check(CLI::Range(1, 16384))
      ->capture_default_str();
  c->add_option("--height", o.height, "Image height in pixels")
      ->check(CLI::Range(1, 16384))
      ->capture_default_str();
  c->add_option("--up", o.up, "Camera up vector X,Y,Z")
      ->delimiter(',')
      ->expected(3)
      ->check(finite())
      ->capture_default_str();
  c->add_option("--fov", o.fov, "Vertical field of view in degrees")
      ->check(open_between(0.0, 180.0))
      ->capture_default_str();
  c->add_option("--near", o.z_near,
                "Near depth (default: fitted so nothing in front of the camera is lost)")
      ->check(above(0.0));
  c->add_option("--far", o.z_far, "Far depth (default: fitted to the data in view)")
      ->check(above(0.0));
  c->add_option("--field", o.field,
                "Field to render: density, or a dataset name such as InternalEnergy")
      ->capture_default_str();
  c->add_flag("--normalize", o.normalize,
              "Shepard-normalised interpolation (default: raw SPH sum)");
  c->add_option("--kernel", o.kernel, "m4 | wendland2")->capture_default_str();
  c->add_option("--tf", o.tf,
                "Transfer function: auto (viridis, or a diverging cool-warm map centred on 0 "
                "for a field of both signs), a colormap name (viridis, magma, inferno, plasma, "
                "cividis, gray, hot, coolwarm) or a JSON file")
      ->capture_default_str();
  c->add_flag("--log", o.log_scale, "Map the field to the transfer function logarithmically");
  c->add_option("--range", o.range,
                "Field range LO,HI mapped onto the transfer function "
                "(default: the particles' values in view)")
      ->delimiter(',')
      ->check(finite());
  for (const runtime::LookNumber& n : runtime::look_numbers()) {
    auto* opt = n.real ? c->add_option(std::string("--") + n.name, o.settings.*n.real, n.help)
                       : c->add_option(std::string("--") + n.name, o.settings.*n.integer, n.help);
    opt->check(look_number(n));
    if (n.show_default) opt->capture_default_str();
  }
  c->add_option("--iso", o.iso, "Iso-values V1,V2,... (iso, mixed)")
      ->delimiter(',')
      ->check(finite());
  c->add_option("--grid", o.grid,
                "dvr/iso/mixed: adaptive (each brick of the perspective grid at the coarsest "
                "level resolving its particles, empty bricks skipped) or full (every vertex); "
                "auto = adaptive for gl and cpu, full for the reference")
      ->check(CLI::IsMember({"auto", "adaptive", "full"}))
      ->capture_default_str();
  c->add_option("--resample-max-radius", o.resample_max_radius,
                "dvr/iso/mixed: particles wider than this many grid cells are resampled into a "
                "coarser level of the perspective grid and interpolated (0 = off, exact; default "
                "8 for dvr, 16 for iso and mixed)")
      ->check(at_least(0.0));
  c->add_option("--backend", o.backend,
                "auto (gl on a GPU, else cpu; --grid full: gl, else reference) | gl | cpu (the "
                "native CPU renderer; volume modes on --grid adaptive) | reference (the exact "
                "double-precision CPU renderer)")
      ->check(CLI::IsMember({"auto", "gl", "cpu", "reference"}))
      ->capture_default_str();
  c->add_option("--gpu-cache", o.gpu_cache,
                "GPU memory for the particles kept from frame to frame (like 2G; 0: none; "
                "auto: a quarter of what the driver says the GPU has, else 1G). Frames on GL draw "
                "from the nodes resident on the GPU, upload only those new to them (least "
                "recently used out first) and place their footprints, slabs or bricks on the "
                "GPU: host work per frame follows the nodes, not their particles")
      ->capture_default_str();
}

void resolve_look(RenderOptions& o) {
  runtime::LookNames n;
  n.mode = o.mode, n.kernel = o.kernel, n.backend = o.backend, n.field = o.field, n.tf = o.tf;
  n.grid = o.grid;
  n.iso = o.iso, n.range = o.range;
  n.normalize = o.normalize, n.log_scale = o.log_scale;
  n.resample_max_radius = o.resample_max_radius;
  runtime::resolve_look(n, o.settings);
  if (o.z_near > 0.0 && o.z_far > 0.0 && !(o.z_far > o.z_near))
    throw std::invalid_argument("--near must be smaller than --far");
}

runtime::SourceOptions source_options(const RenderOptions& o) {
  runtime::SourceOptions so;
  so.particle_type = o.particle_type;
  so.field = o.field;
  so.density = o.settings.field.reads_density();
  so.quality = o.quality;
  so.frame_bytes = frame_memory_budget(o);
  so.skip_bad = o.skip_bad_nodes;
  so.periodic = o.periodic != "off";
  so.tile = o.periodic == "tile";
  so.tile_far = o.z_far;
  // Column frames of the density read a snapshot's columns where they lie, but on the reference
  // renderer, which takes ViewParticles (it would copy them each frame).
  so.map =
      o.settings.mode == runtime::RenderMode::Column && !so.density && o.backend != "reference";
  return so;
}

runtime::FrameBudget frame_budget(const runtime::FrameSource& source, const RenderOptions& o,
                                  double target_seconds, const std::string& option) {
  if (!source.is_store())
    throw std::invalid_argument(option +
                                " needs a LOD store input: a snapshot has no levels of detail to "
                                "choose from (make one with `sphstream preprocess`)");
  // The volume modes' adaptive grid is the budget's second knob (frame_budget.h).
  const runtime::RenderSettings& s = o.settings;
  const bool grid = s.mode != runtime::RenderMode::Column && s.grid == runtime::GridKind::Adaptive;
  return runtime::FrameBudget(target_seconds, source.max_particles(), 1000,
                              grid ? kMaxBudgetGridScale : 1.0);
}

runtime::FrameRequest frame_request(const RenderOptions& o, const runtime::ViewTransform& view) {
  return {view, o.settings, o.z_near, o.z_far, o.inputs.front()};
}

runtime::FrameRequest frame_request(const RenderOptions& o, const runtime::ViewTransform& view,
                                    const runtime::FrameBudget& budget) {
  runtime::FrameRequest r = frame_request(o, view);
  r.settings.grid_cell_factor *= budget.grid_scale();
  return r;
}

std::uint64_t gpu_cache_bytes(const RenderOptions& o) {
  if (o.gpu_cache == "auto") return runtime::kGpuCacheAuto;
  if (o.gpu_cache == "0") return 0;
  try {
    return preprocess::parse_size(o.gpu_cache);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("--gpu-cache: ") + e.what());
  }
}

std::unique_ptr<runtime::Renderer> make_renderer(const RenderOptions& o) {
  return runtime::make_renderer(o.backend, gpu_cache_bytes(o));
}

double fit_distance(const glm::dvec3& lo, const glm::dvec3& hi, double fov_deg) {
  return 0.5 * glm::length(hi - lo) / std::sin(0.5 * fov_deg * M_PI / 180.0);
}

std::uint64_t physical_memory() {
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGE_SIZE);
  return pages > 0 && page > 0 ? std::uint64_t(pages) * std::uint64_t(page)
                               : std::uint64_t(8) << 30;
}

std::uint64_t frame_memory_budget(const RenderOptions& o) {
  return o.memory.empty() ? physical_memory() / 2 : size_option("--memory", o.memory, false);
}

runtime::ViewTransform checked_view(const runtime::Camera& cam, const std::string& input) {
  try {
    return runtime::ViewTransform(cam);
  } catch (const std::invalid_argument& e) {
    throw formats::InputError(input, "", -1,
                              std::string(e.what()) +
                                  " (without --eye/--look-at the camera is fitted to the "
                                  "particles' extent, which may overflow)");
  }
}

// An unset --range is NaN, which to_rgb8 takes as automatic.
std::vector<unsigned char> shown_rgb(const runtime::Image& image,
                                     const runtime::RenderSettings& asked) {
  return runtime::to_rgb8(image, asked.range_min, asked.range_max, asked.tf);
}

void write_image(const std::string& path, const runtime::Image& image,
                 const runtime::RenderSettings& asked, runtime::FileWrite how) {
  runtime::write_png(path, image, asked.range_min, asked.range_max, asked.tf, how);
}

void write_json(const std::string& path, const nlohmann::json& j, runtime::FileWrite how) {
  formats::AtomicFile file(path, how);
  {
    std::ofstream out(file.temp_path());
    out << j.dump(2) << "\n";
    if (!out) throw std::runtime_error(path + ": write failed");
  }
  file.commit();
}

}  // namespace sphstream::app
