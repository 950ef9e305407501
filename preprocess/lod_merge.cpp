// The LOD merge of lod_merge.h. Positions are accumulated relative to the node's corner so that
// coordinates offset by 1e9 keep their precision.
#include "preprocess/lod_merge.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

namespace sphstream::preprocess {

double kernel_variance_of(const std::string& kernel) {
  if (kernel == "m4") return 0.9;
  if (kernel == "wendland2") return 0.8;
  throw std::invalid_argument("unknown kernel '" + kernel + "' (m4 | wendland2)");
}

NodeParticles merge_representatives(const std::vector<const NodeParticles*>& children,
                                    const std::array<double, 3>& lo, double side,
                                    const MergeConfig& config) {
  // Gather (child, index) of every input particle with its grid cell.
  struct Item {
    std::uint32_t cell;
    std::uint32_t child;
    std::uint32_t index;
  };
  std::vector<Item> items;
  const int g = config.grid;
  const double per_cell = g / side;
  bool density = false;
  const formats::ParticleBatch* first = nullptr;
  for (std::uint32_t c = 0; c < children.size(); ++c) {
    const formats::ParticleBatch& p = children[c]->p;
    if (!first && p.size()) first = &p;
    density = density || p.has_density();
    for (std::uint32_t i = 0; i < p.size(); ++i) {
      const double v[3] = {p.x[i], p.y[i], p.z[i]};
      std::uint32_t k[3];
      for (int a = 0; a < 3; ++a)
        k[a] = static_cast<std::uint32_t>(
            std::clamp(std::floor((v[a] - lo[a]) * per_cell), 0.0, double(g - 1)));
      items.push_back({(k[2] * g + k[1]) * g + k[0], c, i});
    }
  }
  std::stable_sort(items.begin(), items.end(),
                   [](const Item& a, const Item& b) { return a.cell < b.cell; });

  NodeParticles out;
  if (!first) return out;
  std::size_t cells = 0;
  for (std::size_t k = 0; k < items.size(); ++k)
    cells += k == 0 || items[k].cell != items[k - 1].cell;
  // Exact capacities: representatives may be held for a long time (chunk roots).
  for (auto* v : {&out.p.x, &out.p.y, &out.p.z, &out.p.h, &out.p.mass, &out.spread})
    v->reserve(cells);
  if (density) out.p.density.reserve(cells);
  for (const auto& [name, column] : first->fields) out.p.fields[name].reserve(cells);
  const double cw = config.kernel_variance;
  for (std::size_t b = 0; b < items.size();) {
    std::size_t e = b;
    while (e < items.size() && items[e].cell == items[b].cell) ++e;
    double m = 0, mx[3] = {0, 0, 0}, vol = 0;
    for (std::size_t k = b; k < e; ++k) {
      const formats::ParticleBatch& p = children[items[k].child]->p;
      const std::uint32_t i = items[k].index;
      m += p.mass[i];
      mx[0] += p.mass[i] * (p.x[i] - lo[0]);
      mx[1] += p.mass[i] * (p.y[i] - lo[1]);
      mx[2] += p.mass[i] * (p.z[i] - lo[2]);
      if (density) vol += p.mass[i] / p.density[i];
    }
    const double rel[3] = {mx[0] / m, mx[1] / m, mx[2] / m};
    double second = 0, spread = 0;
    std::vector<double> weighted(out.p.fields.size(), 0.0);
    for (std::size_t k = b; k < e; ++k) {
      const NodeParticles& child = *children[items[k].child];
      const formats::ParticleBatch& p = child.p;
      const std::uint32_t i = items[k].index;
      const double dx = (p.x[i] - lo[0]) - rel[0], dy = (p.y[i] - lo[1]) - rel[1],
                   dz = (p.z[i] - lo[2]) - rel[2];
      const double d2 = dx * dx + dy * dy + dz * dz;
      second += p.mass[i] * (d2 + cw * p.h[i] * p.h[i]);
      spread += child.spread[i] + p.mass[i] * d2;
      std::size_t f = 0;
      for (const auto& [name, column] : p.fields) weighted[f++] += p.mass[i] * column[i];
    }
    out.p.x.push_back(lo[0] + rel[0]);
    out.p.y.push_back(lo[1] + rel[1]);
    out.p.z.push_back(lo[2] + rel[2]);
    out.p.mass.push_back(m);
    out.p.h.push_back(std::sqrt(second / (m * cw)));
    if (density) out.p.density.push_back(m / vol);
    std::size_t f = 0;
    for (auto& [name, column] : out.p.fields) column.push_back(weighted[f++] / m);
    out.spread.push_back(spread);
    b = e;
  }
  return out;
}

double displacement(const NodeParticles& node) {
  double s = 0, m = 0;
  for (std::size_t i = 0; i < node.size(); ++i) {
    s += node.spread[i];
    m += node.p.mass[i];
  }
  return m > 0 ? std::sqrt(s / m) : 0.0;
}

}  // namespace sphstream::preprocess
