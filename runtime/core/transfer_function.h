// TransferFunction: t ∈ [0, 1] → (r, g, b, α), piecewise linear.
//
// Built from a colormap name (colour from the map, α = t, a linear opacity ramp), from a JSON
// file of control points, or from the same JSON given inline (a spec starting with '{'),
// documented in docs/transfer_function.md:
//   {"points": [{"t": 0.0, "rgb": [0,0,0], "alpha": 0.0}, {"t": 1.0, "rgb": [1,1,1], "alpha": 1}]}
//   or {"colormap": "magma", "alpha": [[0.0, 0.0], [0.5, 0.1], [1.0, 1.0]]}
// Both renderers sample the same baked table (bake(), linear interpolation between entries), so
// the CPU reference and the GL renderer classify identically.
#pragma once

#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "runtime/core/render_settings.h"

namespace sphstream::runtime {

using Rgba = std::array<double, 4>;

// The diverging default for a field whose range straddles 0 (RenderSettings::tf "auto"): Moreland's
// blue–white–red cool-warm map, centred on t = 1/2 (field value 0 on the symmetric range), with
// opacity |2t − 1| growing away from the centre, so that values near 0 — and the 0 of empty
// space — are transparent and both signs are equally visible.
inline constexpr const char* kDivergingTf =
    R"({"colormap": "coolwarm", "alpha": [[0.0, 1.0], [0.5, 0.0], [1.0, 1.0]]})";

class TransferFunction {
 public:
  // `spec` is a colormap name or the path of a JSON file ("auto" unresolved: viridis); throws
  // std::invalid_argument naming the file and the bad entry.
  static TransferFunction from_spec(const std::string& spec);

  Rgba sample(double t) const;  // exact piecewise-linear evaluation, t clamped to [0, 1]

  // n RGBA entries at t_i = i/(n−1), interleaved, for the GPU lookup table.
  static constexpr int kBakedSize = 1024;
  std::vector<float> bake(int n = kBakedSize) const;

 private:
  std::vector<double> t_;
  std::vector<Rgba> values_;
};

// Field value → transfer-function coordinate t (unclamped), linear or log10 over
// [range_min, range_max] of resolved settings. Non-positive values map to -inf under log scale.
double tf_coordinate(double value, const RenderSettings& s);

// The opacity at field value 0 as both renderers look it up (the baked table), for resolved
// settings: > 0 means that empty space, where the field is 0, would be opaque without coverage.
double opacity_at_zero(const RenderSettings& s);

// Linear interpolation into a baked table as the GPU does (clamp to edge, entry centres at
// t_i = i/(n−1)), in double.
Rgba sample_baked(const std::vector<float>& baked, double t);

// The transfer function as the CPU renderers classify with it per sample: the baked table and
// tf_coordinate with the range's logarithms taken once and natural logarithms (the same
// coordinate to rounding; three log10 per sample were a quarter of a log-scale ray march).
class Classifier {
 public:
  explicit Classifier(const RenderSettings& s);
  double coordinate(double value) const {
    if (!log_) return (value - lo_) / span_;
    if (!(value > 0.0)) return -std::numeric_limits<double>::infinity();
    return (std::log(value) - lo_) / span_;
  }
  Rgba at(double value) const { return sample_baked(baked_, coordinate(value)); }
  const std::vector<float>& baked() const { return baked_; }
  // coordinate(v) = (v − lo)/span, or (ln v − lo)/span on a log scale.
  bool log_scale() const { return log_; }
  double lo() const { return lo_; }
  double span() const { return span_; }

 private:
  std::vector<float> baked_;
  bool log_;
  double lo_, span_;  // range_min and the range's span, or their natural logarithms
};

}  // namespace sphstream::runtime
