// Colormaps as short anchor tables (colormap.h), interpolated linearly in t.
//
// The anchors are colours of the published maps (matplotlib's perceptually uniform family, Kenneth
// Moreland's cool-warm, the classic "hot") sampled at a few values of t, written out here by hand;
// linear interpolation between 9–11 anchors keeps them within a few 1/255 of the originals, which
// is plenty for pictures and has no bearing on accuracy tests (those use "gray").
#include "runtime/core/colormap.h"

#include <algorithm>
#include <stdexcept>

namespace sphstream::runtime {
namespace {

struct Anchor {
  double t;
  Rgb rgb;
};

struct Colormap {
  const char* name;
  std::vector<Anchor> anchors;  // ascending t, first 0, last 1
};

const std::vector<Colormap>& colormaps() {
  static const std::vector<Colormap> maps = {
      {"viridis",
       {{0.0, {0.267, 0.005, 0.329}},
        {0.125, {0.283, 0.141, 0.458}},
        {0.25, {0.230, 0.322, 0.546}},
        {0.375, {0.173, 0.449, 0.558}},
        {0.5, {0.128, 0.567, 0.551}},
        {0.625, {0.158, 0.684, 0.502}},
        {0.75, {0.369, 0.789, 0.383}},
        {0.875, {0.678, 0.864, 0.190}},
        {1.0, {0.993, 0.906, 0.144}}}},
      {"magma",
       {{0.0, {0.001, 0.000, 0.014}},
        {0.125, {0.079, 0.054, 0.212}},
        {0.25, {0.232, 0.060, 0.438}},
        {0.375, {0.390, 0.100, 0.502}},
        {0.5, {0.550, 0.161, 0.506}},
        {0.625, {0.716, 0.215, 0.475}},
        {0.75, {0.869, 0.288, 0.409}},
        {0.875, {0.973, 0.462, 0.361}},
        {0.9375, {0.993, 0.685, 0.478}},
        {1.0, {0.987, 0.991, 0.750}}}},
      {"inferno",
       {{0.0, {0.001, 0.000, 0.014}},
        {0.125, {0.087, 0.045, 0.225}},
        {0.25, {0.258, 0.039, 0.406}},
        {0.375, {0.416, 0.090, 0.433}},
        {0.5, {0.578, 0.148, 0.404}},
        {0.625, {0.736, 0.216, 0.330}},
        {0.75, {0.865, 0.317, 0.226}},
        {0.875, {0.955, 0.469, 0.100}},
        {0.9375, {0.978, 0.680, 0.160}},
        {1.0, {0.988, 0.998, 0.645}}}},
      {"plasma",
       {{0.0, {0.050, 0.030, 0.528}},
        {0.125, {0.255, 0.014, 0.615}},
        {0.25, {0.418, 0.001, 0.658}},
        {0.375, {0.563, 0.052, 0.642}},
        {0.5, {0.693, 0.165, 0.565}},
        {0.625, {0.798, 0.280, 0.470}},
        {0.75, {0.881, 0.393, 0.383}},
        {0.875, {0.949, 0.518, 0.296}},
        {0.9375, {0.988, 0.652, 0.211}},
        {1.0, {0.940, 0.975, 0.131}}}},
      {"cividis",
       {{0.0, {0.000, 0.135, 0.305}},
        {0.125, {0.124, 0.227, 0.430}},
        {0.25, {0.263, 0.310, 0.420}},
        {0.375, {0.375, 0.393, 0.431}},
        {0.5, {0.487, 0.482, 0.471}},
        {0.625, {0.600, 0.573, 0.471}},
        {0.75, {0.726, 0.672, 0.432}},
        {0.875, {0.855, 0.780, 0.350}},
        {1.0, {0.996, 0.909, 0.218}}}},
      {"gray", {{0.0, {0.0, 0.0, 0.0}}, {1.0, {1.0, 1.0, 1.0}}}},
      // Black → red → yellow → white, each channel a linear ramp: exact with four anchors.
      {"hot",
       {{0.0, {0.0416, 0.0, 0.0}},
        {0.365, {1.0, 0.0, 0.0}},
        {0.746, {1.0, 1.0, 0.0}},
        {1.0, {1.0, 1.0, 1.0}}}},
      {"coolwarm",
       {{0.0, {0.230, 0.299, 0.754}},
        {0.125, {0.384, 0.510, 0.918}},
        {0.25, {0.553, 0.690, 0.996}},
        {0.375, {0.722, 0.816, 0.976}},
        {0.5, {0.867, 0.867, 0.867}},
        {0.625, {0.961, 0.769, 0.678}},
        {0.75, {0.957, 0.604, 0.482}},
        {0.875, {0.871, 0.376, 0.302}},
        {1.0, {0.706, 0.016, 0.150}}}},
  };
  return maps;
}

const Colormap* find(const std::string& name) {
  for (const auto& m : colormaps())
    if (name == m.name || (name == "grey" && std::string(m.name) == "gray")) return &m;
  return nullptr;
}

const Colormap& find_or_throw(const std::string& name) {
  const Colormap* m = find(name);
  if (!m) {
    std::string known;
    for (const auto& n : colormap_names()) known += (known.empty() ? "" : ", ") + n;
    throw std::invalid_argument("unknown colormap '" + name + "' (known: " + known + ")");
  }
  return *m;
}

}  // namespace

bool has_colormap(const std::string& name) { return find(name) != nullptr; }

std::vector<std::string> colormap_names() {
  std::vector<std::string> names;
  for (const auto& m : colormaps()) names.emplace_back(m.name);
  return names;
}

std::vector<double> colormap_anchors(const std::string& name) {
  std::vector<double> t;
  for (const auto& a : find_or_throw(name).anchors) t.push_back(a.t);
  return t;
}

Rgb sample_colormap(const std::string& name, double t) {
  const auto& a = find_or_throw(name).anchors;
  if (!(t > 0.0)) return a.front().rgb;  // also NaN
  if (t >= 1.0) return a.back().rgb;
  const auto hi =
      std::upper_bound(a.begin(), a.end(), t, [](double v, const Anchor& x) { return v < x.t; });
  const auto lo = hi - 1;
  const double f = (t - lo->t) / (hi->t - lo->t);
  Rgb c;
  for (int k = 0; k < 3; ++k) c[k] = lo->rgb[k] + f * (hi->rgb[k] - lo->rgb[k]);
  return c;
}

}  // namespace sphstream::runtime
