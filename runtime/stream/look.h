// The look of a frame as a user names it — the command line's look options, the Python module's
// keywords — and its resolution into RenderSettings, in one place so that both render alike.
#pragma once

#include <cstdint>
#include <limits>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "runtime/core/render_settings.h"
#include "runtime/core/renderer.h"

namespace sphstream::runtime {

// The look's names and lists; the numbers of RenderSettings are set directly (LookNumber).
struct LookNames {
  std::string mode = "column", kernel = "m4", backend = "auto", field = "density", tf = "auto";
  std::string grid = "auto";  // volume modes: full for the reference, adaptive otherwise
  std::vector<double> iso, range;
  bool normalize = false, log_scale = false;
  // NaN: per mode (8 cells for dvr, kIsoResampleMaxRadius for iso and mixed).
  double resample_max_radius = std::numeric_limits<double>::quiet_NaN();
};

// Sets s's mode, kernel, field, transfer function, iso-values, range and grid from `names`, and
// the defaults that follow from them (RenderSettings). Throws std::invalid_argument naming the
// option ("--mode iso needs --iso V1[,V2...]").
void resolve_look(const LookNames& names, RenderSettings& s);

// "auto" (AutoRenderer), "gl", "cpu" or "reference"; std::invalid_argument otherwise.
// gpu_cache_bytes: the GL renderer's GPU node cache (gl, and auto when it takes GL); 0: none;
// kGpuCacheAuto: the GL renderer's choice (GlRenderer::auto_gpu_cache_bytes).
inline constexpr std::uint64_t kGpuCacheAuto = ~std::uint64_t(0);
std::unique_ptr<Renderer> make_renderer(const std::string& backend,
                                        std::uint64_t gpu_cache_bytes = 0);

// A numeric knob of RenderSettings with the values it takes: the command line's --NAME and the
// Python module's keyword (NAME with '_' for '-') check the same bounds.
struct LookNumber {
  const char* name;  // "min-h-cells"
  const char* help;
  double RenderSettings::*real = nullptr;  // or
  int RenderSettings::*integer = nullptr;
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;      // (lo, hi] rather than [lo, hi]
  bool show_default = true;  // the default is a number (not a NaN "fitted" one)
  bool accepts(double v) const;
  std::string wants() const;  // ">= 0", "> 0", "in [0, 1]", "an integer in [2, 2048]"
};
std::span<const LookNumber> look_numbers();
// Throws std::invalid_argument "--NAME: V is not ..." unless the number accepts `value`.
void set_look_number(RenderSettings& s, const LookNumber& number, double value);

}  // namespace sphstream::runtime
