#include "runtime/core/lod_cut.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>

namespace sphstream::runtime {
namespace {

struct GrownCell {
  glm::dvec3 corner[8];  // view space
};

GrownCell grown_cell(const formats::NodeRecord& n, const ViewTransform& view,
                     const glm::dvec3& shift = glm::dvec3(0.0)) {
  const double pad = 2.0 * n.scale;
  GrownCell c;
  for (int k = 0; k < 8; ++k) {
    const glm::dvec3 world((k & 1) ? n.hi[0] + pad : n.lo[0] - pad,
                           (k & 2) ? n.hi[1] + pad : n.lo[1] - pad,
                           (k & 4) ? n.hi[2] + pad : n.lo[2] - pad);
    c.corner[k] = view.to_view(world + shift);
  }
  return c;
}

bool outside_frustum(const GrownCell& c, double tx, double ty) {
  return corners_outside_frustum(c.corner, tx, ty);
}

double min_depth(const GrownCell& c) {
  double z = c.corner[0].z;
  for (const auto& p : c.corner) z = std::min(z, p.z);
  return z;
}

}  // namespace

std::vector<std::uint32_t> lod_cut(const std::vector<formats::NodeRecord>& nodes,
                                   const ViewTransform& view, double lambda, LodCutStats* stats,
                                   const PeriodicBox& box) {
  LodCutStats local;
  LodCutStats& st = stats ? *stats : local;
  std::vector<std::uint32_t> selected;
  if (nodes.empty()) return selected;
  const double ty = view.tan_half_fov_y(), tx = ty * view.aspect();
  const double kappa = view.pixel_angle();
  std::vector<std::uint32_t> stack{0};
  while (!stack.empty()) {
    const std::uint32_t i = stack.back();
    stack.pop_back();
    const formats::NodeRecord& n = nodes[i];
    ++st.nodes_visited;
    // The node as it is and, in a periodic box, its images across the faces its grown cell
    // crosses (their particles reach into the box from the other side): visible if any is.
    bool visible = false;
    double z_min = std::numeric_limits<double>::infinity();
    const double pad = 2.0 * n.scale;
    // Per axis: no shift, +L and −L (a grown cell may cross both faces of an axis).
    double shifts[3][3];
    int count[3];
    for (int a = 0; a < 3; ++a) {
      count[a] = 0;
      shifts[a][count[a]++] = 0.0;
      if (!box.enabled()) continue;
      if (n.lo[a] - pad < box.lo[a]) shifts[a][count[a]++] = box.size;
      if (n.hi[a] + pad > box.lo[a] + box.size) shifts[a][count[a]++] = -box.size;
    }
    for (int sx = 0; sx < count[0]; ++sx)
      for (int sy = 0; sy < count[1]; ++sy)
        for (int sz = 0; sz < count[2]; ++sz) {
          const GrownCell cell =
              grown_cell(n, view, glm::dvec3(shifts[0][sx], shifts[1][sy], shifts[2][sz]));
          if (outside_frustum(cell, tx, ty)) continue;
          visible = true;
          z_min = std::min(z_min, min_depth(cell));
        }
    if (!visible) {
      ++st.nodes_culled;
      continue;
    }
    const bool coarse_enough = z_min > 0.0 && n.scale <= lambda * kappa * z_min;
    if (n.leaf() || n.first_child == formats::kNoNode || coarse_enough) {
      selected.push_back(i);
      ++st.nodes_selected;
      st.leaves_selected += n.leaf() ? 1 : 0;
      st.particles_selected += n.count;
      continue;
    }
    for (int c = 0; c < n.child_count(); ++c) stack.push_back(n.first_child + std::uint32_t(c));
  }
  std::sort(selected.begin(), selected.end());
  return selected;
}

namespace {

// The smallest λ' >= lambda with count(λ') <= max_particles (see lod_cut.h).
template <class Count>
double fit_quality(double lambda, std::uint64_t max_particles, Count count) {
  if (count(lambda) <= max_particles) return lambda;
  // Bracket [fits_not, fits] by doublings, then bisect log λ to 1%.
  double lo = lambda, hi = lambda;
  for (int k = 0; k < 20; ++k) {
    hi = (hi > 0.0 ? hi : 1e-3) * 2.0;
    if (count(hi) <= max_particles) break;
    lo = hi;
  }
  if (count(hi) > max_particles) return hi;
  while (hi > lo * 1.01) {
    const double mid = lo > 0.0 ? std::sqrt(lo * hi) : 0.5 * hi;
    (count(mid) <= max_particles ? hi : lo) = mid;
  }
  return hi;
}

}  // namespace

double fit_lod_quality(const std::vector<formats::NodeRecord>& nodes, const ViewTransform& view,
                       double lambda, std::uint64_t max_particles, const PeriodicBox& box) {
  return fit_quality(lambda, max_particles, [&](double l) {
    LodCutStats st;
    lod_cut(nodes, view, l, &st, box);
    return st.particles_selected;
  });
}

double fit_lod_quality(const std::vector<formats::NodeRecord>& nodes,
                       std::span<const ViewTransform> views, double lambda,
                       std::uint64_t max_particles) {
  return fit_quality(lambda, max_particles, [&](double l) {
    std::uint64_t n = 0;
    for (const ViewTransform& v : views) {
      LodCutStats st;
      lod_cut(nodes, v, l, &st);
      n += st.particles_selected;
    }
    return n;
  });
}

void CutDisplacement::add(const formats::NodeRecord& node, const ViewTransform& view,
                          const glm::dvec3& shift) {
  mass += node.mass;
  if (node.leaf() || node.displacement <= 0.0) return;
  coarse_mass += node.mass;
  const glm::dvec3 centre(0.5 * (node.lo[0] + node.hi[0]), 0.5 * (node.lo[1] + node.hi[1]),
                          0.5 * (node.lo[2] + node.hi[2]));
  // The centre's depth is the typical one of the node's mass; a node around the camera (only
  // ever a stand-in: cuts refine those) has its mass at about half its side from the eye.
  const double z = std::max(view.to_view(centre + shift).z, 0.5 * (node.hi[0] - node.lo[0]));
  const double delta = node.displacement / (view.pixel_angle() * z);
  sum_m_delta2 += node.mass * delta * delta;
  max_delta = std::max(max_delta, delta);
}

bool is_store_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char magic[sizeof formats::kStoreMagic] = {};
  in.read(magic, sizeof magic);
  return in && std::memcmp(magic, formats::kStoreMagic, sizeof magic) == 0;
}

}  // namespace sphstream::runtime
