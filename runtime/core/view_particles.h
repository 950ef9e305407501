// ViewParticles: a ParticleBatch made camera-relative, in double, with the two weights every
// renderer sums (DESIGN.md, SPH conventions):
//   q_j = (m_j/ρ_j)·A_j   numerator of the estimate  A(x) = Σ q_j W_j(x); for the density field
//                         A_j = ρ_j, so q_j = m_j and ρ_j is not needed;
//   w_j = m_j/ρ_j         volume: Shepard denominator and coverage Σ w_j W_j(x), filled when
//                         normalising, or when FieldSpec::weights and the input has the density.
// Column density of the field is Σ q_j F_j along the ray (F the kernel's line integral).
// Only particles whose support sphere (radius 2h) meets the frustum (z > 0 side included) are kept.
#pragma once

#include <cstddef>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "formats/particle_batch.h"
#include "runtime/core/camera.h"
#include "runtime/core/periodic.h"
#include "runtime/core/uninitialized.h"

namespace sphstream::runtime {

struct FieldSpec {
  std::string name = "density";  // "density" or a column name of the batch (e.g. InternalEnergy)
  bool normalize = false;        // Shepard normalisation (needs density)
  // Fill w wherever the density exists, for the volume modes' coverage and default absorption
  // (render_settings.h); the column mode needs neither and saves 8 bytes a particle.
  bool weights = true;
  bool is_density() const { return name == "density" || name == "Density"; }
  // Whether a frame of this field reads the particles' density: for m/ρ (normalising, a field
  // other than the density, the weights w). The column density of the density field does not.
  bool reads_density() const { return normalize || !is_density() || weights; }
};

struct ViewParticles {
  // Filled in parallel, each once: not zeroed first (uninitialized.h).
  UninitializedVector<double> x, y, z;  // view space (camera.h), same length unit as the input
  UninitializedVector<double> h;        // smoothing length as read (before any widening)
  UninitializedVector<double> q;        // numerator weight
  UninitializedVector<double> w;        // volume m/ρ; empty without normalize or weights + density
  // Range of the field's particle values A_j over the kept particles (for the density field
  // ρ_j when the input has it, else NaN): the default transfer-function range.
  double value_min = 0.0, value_max = 0.0;
  // A periodic box: the field is zero outside it (periodic.h); disabled otherwise.
  ClipBox clip;
  std::size_t size() const { return x.size(); }
  void reserve(std::size_t n);
};

// Throws formats::InputError (naming `source`) when the field is missing, or when the density
// needed for m/ρ is absent.
// With `clip` enabled, particles whose support lies wholly outside the box are dropped too and
// the box is carried in the result.
ViewParticles make_view_particles(const formats::ParticleBatch& batch, const ViewTransform& view,
                                  const FieldSpec& field, const std::string& source,
                                  const ClipBox& clip = {});
// The same for particles held in several batches (the nodes of a LOD cut), in their order,
// without concatenating them first: two parallel passes over blocks (count the kept particles,
// then write them at their prefix offsets), so the peak is the inputs plus the output.
// `shifts` (empty, or one per part) moves each part's positions by a world-space vector first:
// the copies of a periodic box (`--periodic tile`) without copying their particles.
ViewParticles make_view_particles(std::span<const formats::ParticleBatch* const> parts,
                                  const ViewTransform& view, const FieldSpec& field,
                                  const std::string& source, const ClipBox& clip = {},
                                  std::span<const glm::dvec3> shifts = {});

// Particles smaller than the local cell are widened to it without losing mass: the kernel stays
// normalised, so Σ q_j W_j integrates to Σ q_j whatever h is. `cell` is the lateral cell (or
// pixel) size per unit depth, κ; min_h_cells = 0 disables widening.
inline double widened_h(double h, double z, double kappa, double min_h_cells) {
  const double floor_h = min_h_cells * kappa * z;
  return h > floor_h ? h : floor_h;
}
// widened_h of every particle.
std::vector<double> widened_smoothing(const ViewParticles& p, double kappa, double min_h_cells);

struct DepthRange {
  double z_near = 0.0, z_far = 0.0;
  bool empty = true;  // no particle in view
  // Volume modes: the perspective grid's slices are evenly spaced up to this depth (0: none;
  // perspective_grid.h).
  double z_uniform = 0.0;
};

// Fits [near, far] to the supports of the particles in view, so that nothing in front of the
// camera is lost: near = min over particles of max(z − 2h, (z + 2h)·near_floor_ratio) (> 0: no
// particle loses more than that fraction of its own depth), far = max(z + 2h), with h the
// smoothing length the renderers draw: widened_h(h, z, kappa, min_h_cells) (a particle far below
// a cell is drawn a cell wide, and its support must not be clipped to its own tiny one: a sheet
// of such particles facing the camera drew nothing at all).
//
// With uniform_slices, kappa > 0 (the grid's lateral cell size per unit depth) and supports
// reaching behind the eye, it also sets z_uniform so that the evenly spaced slices near the eye are
// δ = h_min/4 apart, h_min the smallest smoothing length among the particles whose supports reach
// into [0, z_uniform] (found by fixed-point iteration: z_uniform only shrinks); supports wider than
// four such slices are then sampled at least as finely as by the geometric slices further out.
// (Up to 16 more passes over the particles: the column mode, which has no slices, asks for none.)
DepthRange fit_depth_range(const ViewParticles& p, double near_floor_ratio = 1e-6,
                           double kappa = 0.0, double min_h_cells = 0.0,
                           bool uniform_slices = true);
// The end of fit_depth_range's evenly spaced slices, z_uniform (0 < result <= z_far): the
// fixed point, from z_far down, of z_c = 0.25 h_min(z_c) / log((2 + κ)/(2 − κ)), at most 16
// steps, with h_min_before(z_c) the smallest smoothing length of the supports reaching in front
// of z_c. (Shared by the host's fit and the GPU's over resident parts, resident_slabs.h.)
double uniform_slices_end(double z_far, double kappa,
                          const std::function<double(double)>& h_min_before);

// `fitted` with the user's near and far planes where given (> 0; a user's near drops z_uniform),
// for a frame of `in_view` particles in view. Throws std::invalid_argument "--near must be
// smaller than --far" when the near plane is not then in front of the far one.
DepthRange with_user_depth(DepthRange fitted, double z_near, double z_far, std::size_t in_view);

}  // namespace sphstream::runtime
