// BrickGrid: the data-adaptive perspective grid (`--grid adaptive`, README "The grid follows the
// data"). The seed adapts the particles to the perspective grid (the LOD cut); this adapts the
// grid to the particles.
//
// The perspective grid (perspective_grid.h) is cut into bricks of kTile × kTile columns × S
// slices (S = slab_slices(), a multiple of 2^kMaxLevel): brick (tx, ty, s) is the closed box of
// vertex indices [16tx, 16tx+16] × [16ty, 16ty+16] × [sS, sS+S]; neighbours share their faces. The
// grid is padded to whole bricks (vertex positions beyond the image edge or z_far are true
// view-space positions all the same). Each brick is
//   - empty (level −1) when no particle's support may reach its closed box: it is neither
//     resampled nor marched (the field is 0 on it, faces included);
//   - else resampled on its level-L lattice, every 2^L-th vertex of the grid (the coarsest level
//     of the perspective grid), with the largest L <= max_level such that the lattice's cells
//     resolve the smallest smoothing length reaching the brick:
//         2^L · max(κ z, ∂z/∂k) <= c · h_min      (at the brick's far end, where cells are widest)
//     c = cell_factor (README: c against error and time). L = 0 is the pixel footprint: the grid
//     is never finer than the image. In depth the level-L lattice is finer: every 2^D-th slice,
//     D = max(L − depth_finer, 0). Rays run along the depth axis, so it is their sampling: where
//     a ray grazes an iso-surface (a silhouette) a crossing between two samples 2^L slices apart
//     is missed or invented, and every such pixel flips. Measured on the water column at
//     c = 0.75 (level 1, reference renderer): exact lattice columns with 2-slice depth steps left
//     16 of its 19 flipped pixels (iso 2.7e-2 rel. L2, dvr 6.4e-3), bilinear 2-pixel columns
//     with every slice left 5 (dvr 8.5e-3).
// Levels along each tile's column of bricks never grow with depth behind a non-empty brick
// (L(s+1) <= L(s)): a brick's near face then takes the field of the brick in front of it (which
// has already been marched), so depth seams need no look-ahead. Lateral seams inside a slab are
// stitched from the coarser side (brick_field.h). Rays are still cast per pixel: each samples the
// bricks of its tile at their own lattice, bilinearly between lattice columns.
//
// The brick lists are conservative: a particle is listed in every tile whose closed column/row
// range its support's projected bounds (widened by one index) may reach, with the slabs its depth
// extent (widened by one slice) may reach. Both renderers (GL and the CPU reference) use exactly
// this object, so they discretise identically.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "runtime/core/perspective_grid.h"
#include "runtime/core/view_particles.h"

namespace sphstream::runtime {

struct BrickGridOptions {
  double cell_factor = 1.0;  // c above
  int max_level = 4;         // <= BrickGrid::kMaxLevel
  // Particle level of detail (RenderSettings::resample_max_radius_cells R, 0 = off): a particle
  // whose support radius spans more than R·2^P pixels at the far side of its support has level
  // P >= 1 (the smallest such P, at most kMaxLevel). In a brick of level L < P it is not sampled
  // exactly but interpolated trilinearly from its exact samples on the brick's level-P lattice,
  // so that a few huge particles over small ones (a halo's outskirts over its core) cost what
  // their size in the image warrants; in bricks of level L >= P it is sampled exactly. Its reach
  // is widened by one level-P cell (2^P indices and slices), where that interpolant still lives.
  double particle_lod_cells = 0.0;
  // The depth lattice of level L is 2^depth_finer times finer than its columns (at most every
  // slice): D above (RenderSettings::grid_depth_finer).
  int depth_finer = 1;
};

struct RenderSettings;
// The options RenderSettings asks for (grid_cell_factor, resample_max_radius_cells,
// grid_depth_finer; every level up to kMaxLevel).
BrickGridOptions brick_grid_options(const RenderSettings& s);

class BrickGrid {
 public:
  static constexpr int kTile = 16;     // columns and rows per brick
  static constexpr int kMaxLevel = 4;  // lattice step 16 = one brick
  static constexpr int kEmpty = -1;
  static constexpr std::size_t kSlabBytes = std::size_t(128) << 20;

  // h_eff: the widened smoothing lengths the renderer resamples with. slab_slices is rounded up
  // to a multiple of 2^kMaxLevel, then lowered (and with it the coarsest level) until one slab's
  // lattices of every level fit kSlabBytes, the SSBO size every GL 4.5 implementation supports.
  BrickGrid(const PerspectiveGrid& grid, const ViewParticles& p, const std::vector<double>& h_eff,
            int slab_slices, const BrickGridOptions& options);
  // The layout alone (tiles, slabs, levels of detail), for a renderer that finds the particles'
  // reach on its device (runtime/gl/resident_bricks.h): set_brick_h_min() then sets the levels;
  // the per-particle figures (tile lists, reach) stay empty.
  BrickGrid(const PerspectiveGrid& grid, int slab_slices, const BrickGridOptions& options);
  // The smallest widened h reaching each brick (brick_index order; +inf: none), and the levels
  // from them.
  void set_brick_h_min(std::vector<float> h_min);
  void set_interpolated_particles(std::uint64_t n) { interpolated_ = n; }
  double cell_factor() const { return cell_factor_; }
  double particle_lod_cells() const { return particle_lod_cells_; }

  const PerspectiveGrid& grid() const { return grid_; }
  int tiles_x() const { return tiles_x_; }
  int tiles_y() const { return tiles_y_; }
  int tile_count() const { return tiles_x_ * tiles_y_; }
  int slabs() const { return slabs_; }
  int slab_slices() const { return slab_slices_; }
  int max_level() const { return max_level_; }
  // Padded vertex counts: columns 0 … 16·tiles_x, rows 0 … 16·tiles_y.
  int padded_columns() const { return kTile * tiles_x_ + 1; }
  int padded_rows() const { return kTile * tiles_y_ + 1; }

  int brick_index(int tx, int ty, int s) const { return (s * tiles_y_ + ty) * tiles_x_ + tx; }
  int level(int tx, int ty, int s) const { return levels_[brick_index(tx, ty, s)]; }
  // Levels of slab s, [ty][tx].
  const std::int8_t* slab_levels(int s) const { return levels_.data() + s * tile_count(); }
  // Smallest widened h reaching the brick (+inf when empty).
  float brick_h_min(int tx, int ty, int s) const { return h_min_[brick_index(tx, ty, s)]; }

  // Particles listed in tile t = ty·tiles_x + tx, ascending; their slab ranges.
  const std::uint32_t* begin(int t) const { return items_.data() + offsets_[t]; }
  const std::uint32_t* end(int t) const { return items_.data() + offsets_[t + 1]; }
  std::uint32_t particle_count() const { return std::uint32_t(reach_.size()); }
  int slab_lo(std::uint32_t n) const { return reach_[n].s_lo; }
  int slab_hi(std::uint32_t n) const { return reach_[n].s_hi; }  // inclusive; < s_lo: none
  // Bit L set when the particle may reach a brick of level L.
  std::uint32_t level_mask(std::uint32_t n) const { return reach_[n].mask; }
  // Its particle level P (BrickGridOptions::particle_lod_cells).
  int particle_level(std::uint32_t n) const { return reach_[n].level; }

  // One slab's lattice of level L over the whole padded grid (the GL renderer holds each level of
  // a slab so, shaders/common/bricks.glsl): columns, rows, slices.
  glm::ivec3 slab_lattice_dims(int level) const {
    return {(kTile * tiles_x_ >> level) + 1, (kTile * tiles_y_ >> level) + 1,
            (slab_slices_ >> depth_level(level)) + 1};
  }

  // Brick lattice of level L: lattice_cells(L) + 1 columns and rows every 2^L indices,
  // depth_cells(L) + 1 slices every depth_step(L) = 2^depth_level(L) slices.
  int lattice_cells(int level) const { return kTile >> level; }
  int depth_level(int level) const { return level > depth_finer_ ? level - depth_finer_ : 0; }
  int depth_step(int level) const { return 1 << depth_level(level); }
  int depth_finer() const { return depth_finer_; }
  int depth_cells(int level) const { return slab_slices_ >> depth_level(level); }
  // The particle LOD lattice of level P (BrickGridOptions::particle_lod_cells): every 2^P-th
  // column, row and slice, isotropic, since its particles span more than R of its cells every
  // way; per slab over the padded grid, and per brick.
  glm::ivec3 lod_lattice_dims(int level) const {
    return {(kTile * tiles_x_ >> level) + 1, (kTile * tiles_y_ >> level) + 1,
            (slab_slices_ >> level) + 1};
  }
  std::size_t lod_brick_vertices(int level) const {
    const std::size_t n = lattice_cells(level) + 1;
    return n * n * std::size_t((slab_slices_ >> level) + 1);
  }
  std::size_t brick_vertices(int level) const {
    const std::size_t n = lattice_cells(level) + 1;
    return n * n * std::size_t(depth_cells(level) + 1);
  }

  // The tile of the non-empty brick of slab s with the highest level whose closed box contains
  // column (i, j) (up to four bricks share a corner), or −1: where lateral seams are stitched
  // from (the coarser side's interpolant).
  int coarsest_tile_containing(int s, int i, int j) const;

  // Particles interpolated from their level-P lattice in some finer brick (particle LOD).
  std::uint64_t interpolated_particles() const { return interpolated_; }

  // Bricks per level (index 0 … kMaxLevel) and empty bricks; lattice vertices of all bricks.
  std::vector<std::uint64_t> bricks_per_level() const;
  std::uint64_t empty_bricks() const;
  std::uint64_t lattice_vertices() const;

 private:
  struct Reach {
    int tx0 = 0, tx1 = -1, ty0 = 0, ty1 = -1;  // inclusive tile range
    int s_lo = 0, s_hi = -1;                   // inclusive slab range
    std::uint32_t mask = 0;
    int level = 0;  // particle level P
  };

  void set_levels();

  const PerspectiveGrid& grid_;
  int tiles_x_ = 0, tiles_y_ = 0, slabs_ = 0, slab_slices_ = 0, max_level_ = kMaxLevel;
  int depth_finer_ = 1;
  double cell_factor_ = 1.0, particle_lod_cells_ = 0.0;
  std::uint64_t interpolated_ = 0;
  std::vector<std::int8_t> levels_;
  std::vector<float> h_min_;
  std::vector<Reach> reach_;
  std::vector<std::uint64_t> offsets_;
  std::vector<std::uint32_t> items_;
};

// Range [lo, hi] of slopes c of the lines x = c·z through the eye that meet the disc of centre
// (a, z) and radius r in a plane containing the depth axis; false when it is unbounded (the disc
// reaches the eye or the z <= 0 half-plane).
bool disc_slope_range(double a, double z, double r, double& lo, double& hi);

struct RenderStats;
// The brick grid's figures in stats.extra["grid"]: bricks per level, empty bricks, lattice
// vertices resampled against the full grid's.
void describe_brick_grid(const BrickGrid& bg, RenderStats& stats);
// A frame ray-cast on the adaptive grid as both CPU renderers report it: the resample and
// raycast times, the grid and slab counts, describe_brick_grid and the samples marched.
void describe_adaptive_frame(const BrickGrid& bg, double resample_s, double raycast_s,
                             int slabs_processed, std::uint64_t samples, RenderStats& st);

}  // namespace sphstream::runtime
