// The options `render` and `fly` share (input, store, camera lens, mode and look), their
// validation into runtime::RenderSettings, and small helpers of both commands.
#pragma once

#include <chrono>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "runtime/core/image.h"
#include "runtime/core/renderer.h"
#include "runtime/core/stage_timer.h"
#include "runtime/stream/frame_budget.h"
#include "runtime/stream/frame_pipeline.h"
#include "runtime/stream/frame_source.h"

namespace sphstream::app {

struct RenderOptions {
  std::vector<std::string> inputs;
  std::string stats;
  std::string mode = "column", kernel = "m4", backend = "auto", field = "density", tf = "auto";
  int width = 512, height = 512, particle_type = 0;
  std::vector<double> up{0.0, 1.0, 0.0}, iso, range;
  double fov = 45.0, z_near = 0.0, z_far = 0.0, quality = 1.0;
  std::string gpu_cache = "auto";  // --gpu-cache: GL's GPU node cache
  std::string memory;  // LOD store input: budget for a frame's particles ("" = half the RAM)
  bool normalize = false, log_scale = false, skip_bad_nodes = false;
  bool force = false;  // replace existing files not of the kind written (never an input)
  std::string periodic = "auto";
  std::string grid = "auto";  // volume modes: full for the reference, adaptive otherwise
  double resample_max_radius = std::numeric_limits<double>::quiet_NaN();  // NaN: per mode
  runtime::RenderSettings settings;
};

// Positional inputs, --type, and the LOD store options (--quality, --memory, --skip-bad-nodes).
void add_input_options(CLI::App* c, RenderOptions& o);
// --width/--height, --up, --fov, --near/--far, --stats and every option of the look (mode,
// field, transfer function, iso-values, levels of detail, backend).
void add_look_options(CLI::App* c, RenderOptions& o);

// What a FrameSource needs from the options (cache and resident sizes are the caller's).
runtime::SourceOptions source_options(const RenderOptions& o);
// A frame's request: the view, the look's settings, --near/--far, the first input for errors.
runtime::FrameRequest frame_request(const RenderOptions& o, const runtime::ViewTransform& view);

// The frame budget (runtime/stream/frame_budget.h) of `option` (--target-ms, --target-fps) for a
// frame time of target_seconds; refused for a snapshot, which has no levels of detail. The volume
// modes on the adaptive grid may get a grid up to kMaxBudgetGridScale times coarser than
// --grid-cell (on this 2-core machine a 512² dvr frame's ray casting costs 1/5 at 8 times the
// cell, and little less further).
inline constexpr double kMaxBudgetGridScale = 8.0;
runtime::FrameBudget frame_budget(const runtime::FrameSource& source, const RenderOptions& o,
                                  double target_seconds, const std::string& option);
// The budget's frame: o's request with the grid cell the budget chose.
runtime::FrameRequest frame_request(const RenderOptions& o, const runtime::ViewTransform& view,
                                    const runtime::FrameBudget& budget);

// Parses and checks the look options into o.settings (throws std::invalid_argument).
void resolve_look(RenderOptions& o);
// --gpu-cache as bytes, runtime::kGpuCacheAuto for "auto" (std::invalid_argument naming the
// option).
std::uint64_t gpu_cache_bytes(const RenderOptions& o);
std::unique_ptr<runtime::Renderer> make_renderer(const RenderOptions& o);

std::uint64_t physical_memory();
// --memory (or half the RAM) as bytes.
std::uint64_t frame_memory_budget(const RenderOptions& o);

using runtime::Clock;
using runtime::seconds_since;
inline glm::dvec3 to_vec3(const std::vector<double>& v) { return {v[0], v[1], v[2]}; }
// How far from the centre of the box [lo, hi] a camera with vertical field of view `fov_deg`
// must be for the box's bounding sphere to fill that field of view: the default camera of
// render, fly --orbit and view.
double fit_distance(const glm::dvec3& lo, const glm::dvec3& hi, double fov_deg);
// The view of `cam`; a camera fitted to data whose extent overflows (a coordinate of -1.6e308)
// is refused as an InputError naming `input`, not as a bare camera error.
runtime::ViewTransform checked_view(const runtime::Camera& cam, const std::string& input);
// Through a temporary name, so a failed write leaves nothing at `path`.
void write_json(const std::string& path, const nlohmann::json& j,
                runtime::FileWrite how = runtime::FileWrite::Atomic);
// The image as render -o writes it and view shows it (runtime::to_rgb8): a column-density image
// coloured by --tf over --range (log10; without --range, four decades below the frame's
// maximum), a volume mode's as composited. `asked` are the settings before resolution.
std::vector<unsigned char> shown_rgb(const runtime::Image& image,
                                     const runtime::RenderSettings& asked);
void write_image(const std::string& path, const runtime::Image& image,
                 const runtime::RenderSettings& asked,
                 runtime::FileWrite how = runtime::FileWrite::Atomic);

}  // namespace sphstream::app
