// CpuSlab: one slab of the data-adaptive grid (brick_grid.h) resampled in float, the cpu
// backend's counterpart of the GL brick renderer's resample_scatter.comp, lod_upsample.comp and
// stitch_bricks.comp. It discretises exactly as they and the double reference
// (reference_adaptive.cpp) do; what differs is how the work is laid out for a CPU:
//   - per brick, not per particle: TBB takes the non-empty bricks in parallel, each brick adds its
//     tile's particles in a fixed order into its own lattice, so there are no atomics and the sums
//     are deterministic;
//   - each tile keeps the particles of its list that reach the current slab (its active list):
//     slabs are built front to back, so a particle joins at its first slab and leaves after its
//     last, and a slab walks only its own particles, not the whole tile list (which holds every
//     depth: the list walks were a third of the resampling at 54 slabs);
//   - each particle visits only the lattice rows and slices its support meets, and its offsets
//     to a row's vertices are affine in the lattice index (formed in double per row, so depths of
//     1e8 lose nothing), the row loop a float kernel evaluation over whole 8-lane chunks;
//   - interpolated particles (particle level P above the brick's level, brick_grid.h) are summed
//     on one brick-local level-P lattice per P and upsampled once per brick, not once per
//     particle (the interpolant is linear in the samples, so the sum is the same).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "runtime/core/brick_grid.h"
#include "runtime/core/kernel.h"
#include "runtime/core/view_particles.h"

namespace sphstream::runtime::cpu {

// The frame's particles as the resampling reads them; x, y and z are the ViewParticles' own,
// which must outlive this.
struct BrickParticles {
  BrickParticles(const ViewParticles& p, const std::vector<double>& h_eff,
                 const PerspectiveGrid& grid, KernelType kernel, bool denominator);
  std::span<const double> x, y, z;   // view space
  std::vector<double> support;       // support radius 2 h_eff
  std::vector<double> k_lo, k_hi;    // continuous slice indices of z ∓ support
  std::vector<float> inv_h, qw, ww;  // 1/h_eff; q/h_eff³ and w/h_eff³ times the kernel's norm
  KernelType kernel;
  bool denominator;  // den (w) is summed: normalising or coverage
};

class CpuSlab {
 public:
  static constexpr int kTile = BrickGrid::kTile;

  CpuSlab(const BrickGrid& bg, const BrickParticles& particles);

  // Resamples slab s: every non-empty brick's lattice, its near face taken from the previous
  // slab's far face (s > 0), lateral seams stitched; then this slab's far face is kept for the
  // next. Slabs are built in order from 0.
  void build(int s);

  int slab() const { return s_; }
  int k0() const { return k0_; }
  double depth(int c) const { return z_[c]; }  // of slice k0 + c, c = 0 … S
  int level(int tx, int ty) const { return levels_[ty * bg_.tiles_x() + tx]; }

  // Brick (tx, ty)'s lattice: num (den) at local vertex (a, b, c) is at [c·slice + b·row + a].
  struct View {
    const float *num = nullptr, *den = nullptr;
    int level = BrickGrid::kEmpty, cells = 0, depth_cells = 0, depth_step = 1;
    std::size_t row = 0, slice = 0;
  };
  View brick(int tx, int ty) const;

  // The trilinear interpolant of the brick containing full-resolution index (i, j, k) (0 in an
  // empty brick) as num, den.
  void sums_at(double i, double j, double k, float& num, float& den) const;

 private:
  struct Brick {
    int level = BrickGrid::kEmpty;
    std::size_t offset = 0;  // into storage_, num then den
  };
  std::size_t row_stride(int level) const;
  std::size_t brick_floats(int level) const;  // num (and den) of a brick of this level
  void resample_brick(int t);
  void take_near_face(int t);
  void stitch_brick(int t);
  void keep_far_face();
  void interpolate(const Brick& b, int tx, int ty, double i, double j, double k, float& num,
                   float& den) const;
  const Brick* coarsest_containing(int i, int j) const;

  const BrickGrid& bg_;
  const BrickParticles& p_;
  int s_ = -1, k0_ = 0;
  std::vector<std::int8_t> levels_;
  std::vector<Brick> bricks_;
  std::vector<int> nonempty_;  // tiles with a non-empty brick in this slab
  void update_active(int t);
  // Each tile's list in order of first slab (stable), [order_begin_[t], order_begin_[t + 1]);
  // cursor_[t] is the first entry not yet taken into active_[t], the tile's particles reaching
  // slab s_ in the order they joined.
  std::vector<std::uint32_t> order_;
  std::vector<std::size_t> order_begin_, cursor_;
  std::vector<std::vector<std::uint32_t>> active_;
  std::vector<float> storage_;
  std::vector<double> z_;                   // depths of slices k0 … k0 + S
  std::vector<float> face_num_, face_den_;  // the previous slab's far face, [j][i] padded
  std::vector<std::int8_t> face_levels_;    // the previous slab's brick levels
  bool have_face_ = false;
};

}  // namespace sphstream::runtime::cpu
