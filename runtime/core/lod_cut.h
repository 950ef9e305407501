// LodCut: which nodes of a LOD store a frame needs (DESIGN.md, "Level of detail").
//
// Starting at the root, a node is dropped when its cell, grown by twice its scale (the scale
// bounds every smoothing length of its subtree, so the grown cell holds every kernel support),
// lies outside the view frustum; it is taken as it is when it is a leaf or when
//     scale ≤ λ · κ · z_min(node),
// κ the lateral cell size per unit depth of the frame (2 tan(θ/2)/height), z_min the smallest
// view depth of the grown cell; otherwise its children are visited. Nodes straddling the camera
// plane (z_min ≤ 0) are always refined, so the particles nearest the eye are the originals. The
// selected nodes partition the tree's visible part: their masses add up to the mass in view.
// λ → 0 selects the leaves in view, i.e. all original particles there.
#pragma once

#include <cmath>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "formats/particle_batch.h"
#include "formats/store_reader.h"
#include "runtime/core/camera.h"
#include "runtime/core/periodic.h"

namespace sphstream::runtime {

struct LodCutStats {
  std::uint64_t nodes_visited = 0, nodes_selected = 0, nodes_culled = 0;
  std::uint64_t leaves_selected = 0, particles_selected = 0;
};

// Indices of the selected nodes, in table order.
// In a periodic box (enabled `box`) a node also counts as visible when an image of it across a
// face its grown cell crosses is, since its particles' images reach into the view from there.
std::vector<std::uint32_t> lod_cut(const std::vector<formats::NodeRecord>& nodes,
                                   const ViewTransform& view, double lambda,
                                   LodCutStats* stats = nullptr, const PeriodicBox& box = {});

// The smallest quality λ' >= lambda whose cut selects at most max_particles particles, found by
// bisection on log λ' (a coarser cut never selects more: a node's representatives are at most
// one per occupied merge cell of its subtree, and its children's cells nest in those). Returns
// lambda when its cut fits; when no λ' up to 2^20·lambda fits (the camera inside the root cell
// always refines it), the coarsest one tried. A renderer's memory is linear in the particles it
// is handed, so this keeps a frame of any store inside a memory budget.
double fit_lod_quality(const std::vector<formats::NodeRecord>& nodes, const ViewTransform& view,
                       double lambda, std::uint64_t max_particles, const PeriodicBox& box = {});
// The same for several views at once (the copies of a tiled periodic box): the particles of all
// their cuts together must fit.
double fit_lod_quality(const std::vector<formats::NodeRecord>& nodes,
                       std::span<const ViewTransform> views, double lambda,
                       std::uint64_t max_particles);

// How far a cut moves the mass in view, in pixels: per node n its displacement D_n (the
// mass-weighted RMS distance of its subtree's originals from their representatives,
// lod_merge.h; 0 for leaves) over the pixel's size at its depth, κ·z_n (z_n the depth of the
// cell's centre, at least half the cell's side).
// The projected displacement is what a coarse cut costs an image: mass sitting δ pixels from
// where the originals are, blurred over the representatives' wider kernels (which keep the
// second moment). δ_rms ≪ 1 px: the cut is as good as the leaves at this resolution.
struct CutDisplacement {
  double mass = 0.0;          // of the nodes added
  double coarse_mass = 0.0;   // of those that are not leaves (representatives)
  double sum_m_delta2 = 0.0;  // Σ M_n δ_n²
  double max_delta = 0.0;     // max δ_n
  void add(const formats::NodeRecord& node, const ViewTransform& view,
           const glm::dvec3& shift = glm::dvec3(0.0));
  double rms() const { return mass > 0.0 ? std::sqrt(sum_m_delta2 / mass) : 0.0; }
  double coarse_fraction() const { return mass > 0.0 ? coarse_mass / mass : 0.0; }
};

// True when the file at `path` starts with the store magic.
bool is_store_file(const std::string& path);

}  // namespace sphstream::runtime
