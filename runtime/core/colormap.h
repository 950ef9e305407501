// Matplotlib-style colormaps (viridis, magma, inferno, plasma, gray, ...), each a short table of
// anchor colours interpolated linearly in t ∈ [0, 1].
#pragma once

#include <array>
#include <string>
#include <vector>

namespace sphstream::runtime {

using Rgb = std::array<double, 3>;

bool has_colormap(const std::string& name);
std::vector<std::string> colormap_names();
// t is clamped to [0, 1]; throws std::invalid_argument for an unknown name.
Rgb sample_colormap(const std::string& name, double t);
// The t of the map's anchors, ascending from 0 to 1: between consecutive anchors the map is
// linear, so a piecewise-linear transfer function with these breakpoints reproduces it exactly.
std::vector<double> colormap_anchors(const std::string& name);
inline Rgb viridis(double t) { return sample_colormap("viridis", t); }

}  // namespace sphstream::runtime
