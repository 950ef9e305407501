// Resolving the look (look.h).
#include "runtime/stream/look.h"

#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include "runtime/core/transfer_function.h"
#include "runtime/cpu/cpu_renderer.h"
#include "runtime/gl/gl_renderer.h"
#include "runtime/reference/reference_renderer.h"
#include "runtime/stream/auto_renderer.h"

namespace sphstream::runtime {

void resolve_look(const LookNames& n, RenderSettings& s) {
  s.mode = parse_mode(n.mode);
  s.kernel = parse_kernel(n.kernel);
  // The column mode needs no volumes m/rho (coverage, default absorption) unless normalising.
  s.field = {n.field, n.normalize, s.mode != RenderMode::Column};
  s.tf = n.tf;
  // A bad --tf (unknown name, unreadable or malformed JSON) is refused before any input is read,
  // in every mode (the column mode colours its image with it).
  if (s.tf != "auto") (void)TransferFunction::from_spec(s.tf);
  s.log_scale = n.log_scale;
  s.iso_values = n.iso;
  if (!n.range.empty()) {
    if (n.range.size() != 2) throw std::invalid_argument("--range takes LO,HI");
    s.range_min = n.range[0];
    s.range_max = n.range[1];
  }
  const bool iso = s.mode == RenderMode::Iso || s.mode == RenderMode::Mixed;
  if (iso && s.iso_values.empty())
    throw std::invalid_argument("--mode " + n.mode + " needs --iso V1[,V2...]");
  s.resample_max_radius_cells = !std::isnan(n.resample_max_radius) ? n.resample_max_radius
                                : iso                              ? kIsoResampleMaxRadius
                                      : RenderSettings{}.resample_max_radius_cells;
  s.grid = n.grid == "auto" ? (n.backend == "reference" ? GridKind::Full : GridKind::Adaptive)
                            : parse_grid(n.grid);
  if (n.backend != "auto" && n.backend != "gl" && n.backend != "cpu" && n.backend != "reference")
    throw std::invalid_argument("--backend must be auto, gl, cpu or reference");
  if (n.backend == "cpu" && s.mode != RenderMode::Column && s.grid != GridKind::Adaptive)
    throw std::invalid_argument("--backend cpu draws --mode " + n.mode +
                                " on --grid adaptive only; --grid full needs --backend gl or "
                                "reference");
}

std::unique_ptr<Renderer> make_renderer(const std::string& backend, std::uint64_t gpu_cache_bytes) {
  if (backend == "gl") {
    auto gl = std::make_unique<gl::GlRenderer>();
    gl->set_gpu_cache(gpu_cache_bytes == kGpuCacheAuto ? gl->auto_gpu_cache_bytes()
                                                       : gpu_cache_bytes);
    return gl;
  }
  if (backend == "cpu") return std::make_unique<cpu::CpuRenderer>();
  if (backend == "auto") return std::make_unique<AutoRenderer>(gpu_cache_bytes);
  if (backend == "reference") return std::make_unique<ReferenceRenderer>();
  throw std::invalid_argument("--backend must be auto, gl, cpu or reference");
}

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

const LookNumber kNumbers[] = {
    {"emission", "Emission per unit length at opacity 1 (default: equal to the absorption)",
     &RenderSettings::emission, nullptr, 0.0, kInf, false, false},
    {"absorption",
     "Absorption per unit length at opacity 1 (default: the densest ray in view reaches optical "
     "depth 4, estimated from the particles; 4/(far-near) without density)",
     &RenderSettings::absorption, nullptr, 0.0, kInf, false, false},
    {"iso-opacity", "Opacity of each iso-surface", &RenderSettings::iso_opacity, nullptr, 0.0, 1.0},
    {"min-h-cells",
     "Widen smoothing lengths to at least this many cells (mass-conserving; 0 = off)",
     &RenderSettings::min_h_cells, nullptr, 0.0},
    {"slab", "Perspective-grid slices per slab", nullptr, &RenderSettings::slab_slices, 2.0,
     2048.0},
    {"splat-max-radius",
     "Column mode: particles wider than this many pixels are splatted into a coarser image level "
     "and upsampled (0 = off)",
     &RenderSettings::splat_max_radius_px, nullptr, 0.0},
    {"grid-cell",
     "Adaptive grid: lattice cells at most this many times the smallest smoothing length "
     "reaching them",
     &RenderSettings::grid_cell_factor, nullptr, 0.0, kInf, true},
    {"grid-depth-finer",
     "Adaptive grid: each brick's lattice is 2^N times finer in depth (along the rays) than "
     "across, down to every slice",
     nullptr, &RenderSettings::grid_depth_finer, 0.0, 4.0},
    {"min-transmittance", "Early ray termination threshold", &RenderSettings::min_transmittance,
     nullptr, 0.0, 1.0},
};

}  // namespace

bool LookNumber::accepts(double v) const {
  if (!std::isfinite(v) || (lo_open ? !(v > lo) : !(v >= lo)) || !(v <= hi)) return false;
  return !integer || v == std::floor(v);
}

std::string LookNumber::wants() const {
  const std::string kind = integer ? "an integer " : "";
  if (hi == kInf) return kind + (lo_open ? "> " : ">= ") + fmt::format("{}", lo);
  return kind + fmt::format("in {}{}, {}]", lo_open ? "(" : "[", lo, hi);
}

std::span<const LookNumber> look_numbers() { return kNumbers; }

void set_look_number(RenderSettings& s, const LookNumber& number, double value) {
  if (!number.accepts(value))
    throw std::invalid_argument(
        fmt::format("--{}: {} is not {}", number.name, value, number.wants()));
  if (number.real)
    s.*number.real = value;
  else
    s.*number.integer = int(value);
}

}  // namespace sphstream::runtime
