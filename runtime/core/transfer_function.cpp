// TransferFunction (transfer_function.h): construction from a colormap name or a JSON file
// (format: docs/transfer_function.md), exact piecewise-linear sampling, the baked GPU table and
// the GPU-equivalent lookup into it.
#include "runtime/core/transfer_function.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "runtime/core/colormap.h"

namespace sphstream::runtime {
namespace {

using nlohmann::json;

[[noreturn]] void fail(const std::string& file, const std::string& entry, const std::string& what) {
  throw std::invalid_argument(file + ": " + entry + ": " + what);
}

double unit_number(const json& v, const std::string& file, const std::string& entry) {
  if (!v.is_number()) fail(file, entry, "expected a number in [0, 1], got " + v.dump());
  const double x = v.get<double>();
  if (!(x >= 0.0 && x <= 1.0)) fail(file, entry, "expected a number in [0, 1], got " + v.dump());
  return x;
}

void check_keys(const json& obj, const std::set<std::string>& allowed, const std::string& file,
                const std::string& where) {
  for (const auto& item : obj.items())
    if (!allowed.count(item.key()))
      fail(file, where.empty() ? item.key() : where + "." + item.key(), "unknown key");
}

}  // namespace

TransferFunction TransferFunction::from_spec(const std::string& spec) {
  if (spec == "auto") return from_spec("viridis");  // resolve_settings picks the real one
  TransferFunction tf;
  if (has_colormap(spec)) {  // colour from the map, α = t
    for (double t : colormap_anchors(spec)) {
      const Rgb c = sample_colormap(spec, t);
      tf.t_.push_back(t);
      tf.values_.push_back({c[0], c[1], c[2], t});
    }
    return tf;
  }
  const bool inline_json = !spec.empty() && spec.front() == '{';
  const std::string file = inline_json ? std::string("inline transfer function") : spec;
  json doc;
  try {
    if (inline_json) {
      doc = json::parse(spec);
    } else {
      if (!std::filesystem::is_regular_file(file))
        throw std::invalid_argument("transfer function '" + spec +
                                    "': neither a colormap name nor a readable file");
      std::ifstream in(file);
      if (!in) fail(file, "file", "cannot open");
      doc = json::parse(in);
    }
  } catch (const json::parse_error& e) {
    fail(file, "file", std::string("invalid JSON: ") + e.what());
  }
  if (!doc.is_object()) fail(file, "top level", "expected an object");
  check_keys(doc, {"points", "colormap", "alpha", "comment"}, file, "");

  if (doc.contains("points")) {
    if (doc.contains("colormap") || doc.contains("alpha"))
      fail(file, "points", "give either \"points\" or \"colormap\" (with \"alpha\"), not both");
    const json& pts = doc["points"];
    if (!pts.is_array() || pts.empty()) fail(file, "points", "expected a non-empty array");
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const std::string e = "points[" + std::to_string(i) + "]";
      const json& p = pts[i];
      if (!p.is_object()) fail(file, e, "expected an object {\"t\", \"rgb\", \"alpha\"}");
      check_keys(p, {"t", "rgb", "alpha"}, file, e);
      for (const char* key : {"t", "rgb", "alpha"})
        if (!p.contains(key)) fail(file, e + "." + key, "missing");
      const double t = unit_number(p["t"], file, e + ".t");
      if (!tf.t_.empty() && t < tf.t_.back())
        fail(file, e + ".t",
             "t must not decrease (previous point has t = " + std::to_string(tf.t_.back()) + ")");
      const json& rgb = p["rgb"];
      if (!rgb.is_array() || rgb.size() != 3)
        fail(file, e + ".rgb", "expected 3 numbers in [0, 1]");
      Rgba v;
      for (int k = 0; k < 3; ++k)
        v[k] = unit_number(rgb[k], file, e + ".rgb[" + std::to_string(k) + "]");
      v[3] = unit_number(p["alpha"], file, e + ".alpha");
      tf.t_.push_back(t);
      tf.values_.push_back(v);
    }
    return tf;
  }

  if (!doc.contains("colormap")) fail(file, "top level", "expected \"points\" or \"colormap\"");
  if (!doc["colormap"].is_string()) fail(file, "colormap", "expected a colormap name");
  const std::string cmap = doc["colormap"].get<std::string>();
  if (!has_colormap(cmap)) fail(file, "colormap", "unknown colormap '" + cmap + "'");
  // Opacity control points (t, α); default the linear ramp.
  std::vector<std::pair<double, double>> alpha = {{0.0, 0.0}, {1.0, 1.0}};
  if (doc.contains("alpha")) {
    const json& a = doc["alpha"];
    if (!a.is_array() || a.empty()) fail(file, "alpha", "expected a non-empty array of [t, alpha]");
    alpha.clear();
    for (std::size_t i = 0; i < a.size(); ++i) {
      const std::string e = "alpha[" + std::to_string(i) + "]";
      if (!a[i].is_array() || a[i].size() != 2) fail(file, e, "expected [t, alpha]");
      const double t = unit_number(a[i][0], file, e + "[0]");
      if (!alpha.empty() && t < alpha.back().first) fail(file, e + "[0]", "t must not decrease");
      alpha.emplace_back(t, unit_number(a[i][1], file, e + "[1]"));
    }
  }
  // Breakpoints: the colormap's anchors and the opacity points, so both stay exact.
  auto alpha_at = [&](double t) {
    if (t <= alpha.front().first) return alpha.front().second;
    if (t >= alpha.back().first) return alpha.back().second;
    std::size_t i = 1;  // first point with t_i > t: at a step, the value after it
    while (alpha[i].first <= t) ++i;
    const auto& [t0, a0] = alpha[i - 1];
    const auto& [t1, a1] = alpha[i];
    return t1 > t0 ? a0 + (t - t0) / (t1 - t0) * (a1 - a0) : a1;
  };
  std::vector<double> ts = colormap_anchors(cmap);
  for (const auto& [t, a] : alpha) ts.push_back(t);
  std::sort(ts.begin(), ts.end());
  ts.erase(std::unique(ts.begin(), ts.end()), ts.end());
  for (double t : ts) {
    const Rgb c = sample_colormap(cmap, t);
    tf.t_.push_back(t);
    tf.values_.push_back({c[0], c[1], c[2], alpha_at(t)});
  }
  // A step in opacity (two alpha points at the same t) needs two breakpoints there.
  for (std::size_t i = 1; i < alpha.size(); ++i) {
    if (alpha[i].first != alpha[i - 1].first) continue;
    const auto it = std::lower_bound(tf.t_.begin(), tf.t_.end(), alpha[i].first);
    const std::size_t k = std::size_t(it - tf.t_.begin());
    Rgba before = tf.values_[k];
    before[3] = alpha[i - 1].second;
    tf.t_.insert(tf.t_.begin() + k, alpha[i].first);
    tf.values_.insert(tf.values_.begin() + k, before);
  }
  return tf;
}

Rgba TransferFunction::sample(double t) const {
  if (!(t > 0.0)) t = 0.0;  // also NaN
  if (t > 1.0) t = 1.0;
  if (t <= t_.front()) return values_.front();
  if (t >= t_.back()) return values_.back();
  const std::size_t hi = std::size_t(std::upper_bound(t_.begin(), t_.end(), t) - t_.begin());
  const std::size_t lo = hi - 1;
  const double f = (t - t_[lo]) / (t_[hi] - t_[lo]);
  Rgba v;
  for (int k = 0; k < 4; ++k) v[k] = values_[lo][k] + f * (values_[hi][k] - values_[lo][k]);
  return v;
}

std::vector<float> TransferFunction::bake(int n) const {
  if (n < 2) throw std::invalid_argument("TransferFunction::bake: need at least 2 entries");
  std::vector<float> out(std::size_t(n) * 4);
  for (int i = 0; i < n; ++i) {
    const Rgba v = sample(double(i) / (n - 1));
    for (int k = 0; k < 4; ++k) out[std::size_t(i) * 4 + k] = float(v[k]);
  }
  return out;
}

double tf_coordinate(double value, const RenderSettings& s) {
  if (s.log_scale) {
    if (!(value > 0.0)) return -std::numeric_limits<double>::infinity();
    const double lo = std::log10(s.range_min), hi = std::log10(s.range_max);
    return (std::log10(value) - lo) / (hi - lo);
  }
  return (value - s.range_min) / (s.range_max - s.range_min);
}

Classifier::Classifier(const RenderSettings& s)
    : baked_(TransferFunction::from_spec(s.tf).bake()), log_(s.log_scale) {
  const double lo = log_ ? std::log(s.range_min) : s.range_min;
  const double hi = log_ ? std::log(s.range_max) : s.range_max;
  lo_ = lo;
  span_ = hi - lo;
}

double opacity_at_zero(const RenderSettings& s) {
  return sample_baked(TransferFunction::from_spec(s.tf).bake(), tf_coordinate(0.0, s))[3];
}

Rgba sample_baked(const std::vector<float>& baked, double t) {
  const int n = int(baked.size() / 4);
  if (!(t > 0.0)) t = 0.0;  // clamp to edge; NaN and −inf land on entry 0
  if (t > 1.0) t = 1.0;
  const double x = t * (n - 1);
  const int i = std::min(int(x), n - 2);
  const double f = x - i;
  Rgba v;
  for (int k = 0; k < 4; ++k) {
    const double a = baked[std::size_t(i) * 4 + k], b = baked[std::size_t(i + 1) * 4 + k];
    v[k] = a + f * (b - a);
  }
  return v;
}

}  // namespace sphstream::runtime
