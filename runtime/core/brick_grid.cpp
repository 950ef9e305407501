// Brick levels and lists of the data-adaptive grid (brick_grid.h).
#include "runtime/core/brick_grid.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "runtime/core/kernel.h"
#include "runtime/core/renderer.h"

namespace sphstream::runtime {

BrickGridOptions brick_grid_options(const RenderSettings& s) {
  return {s.grid_cell_factor, BrickGrid::kMaxLevel, s.resample_max_radius_cells,
          s.grid_depth_finer};
}

int BrickGrid::coarsest_tile_containing(int s, int i, int j) const {
  const std::int8_t* lv = slab_levels(s);
  int best = -1;
  for (int tx : {i / kTile - 1, i / kTile})
    for (int ty : {j / kTile - 1, j / kTile}) {
      if (tx < 0 || ty < 0 || tx >= tiles_x_ || ty >= tiles_y_) continue;
      if (i < kTile * tx || i > kTile * (tx + 1) || j < kTile * ty || j > kTile * (ty + 1))
        continue;
      const int t = ty * tiles_x_ + tx;
      if (lv[t] != kEmpty && (best < 0 || lv[t] > lv[best])) best = t;
    }
  return best;
}

bool disc_slope_range(double a, double z, double r, double& lo, double& hi) {
  const double den = z * z - r * r;
  if (!(z > r) || !(den > 0.0)) return false;
  const double disc = std::sqrt(std::max(0.0, a * a + den));
  lo = (a * z - r * disc) / den;
  hi = (a * z + r * disc) / den;
  return true;
}

namespace {

// Inclusive range of tiles whose closed index range [16t, 16t+16] may meet the continuous index
// interval [a, b] widened by one index, clamped to [0, tiles − 1].
void tile_range(double a, double b, int tiles, int& t0, int& t1) {
  const double k = BrickGrid::kTile;
  t0 = int(std::clamp(std::floor((a - 1.0) / k), 0.0, double(tiles - 1)));
  t1 = int(std::clamp(std::floor((b + 1.0) / k), 0.0, double(tiles - 1)));
  if (b + 1.0 < 0.0 || a - 1.0 > k * tiles) t1 = t0 - 1;  // wholly beside the padded grid
}

}  // namespace

BrickGrid::BrickGrid(const PerspectiveGrid& grid, int slab_slices, const BrickGridOptions& options)
    : grid_(grid),
      cell_factor_(options.cell_factor),
      particle_lod_cells_(options.particle_lod_cells) {
  tiles_x_ = (grid.columns() + kTile - 1) / kTile;
  tiles_y_ = (grid.rows() + kTile - 1) / kTile;
  max_level_ = std::clamp(options.max_level, 0, kMaxLevel);
  depth_finer_ = std::clamp(options.depth_finer, 0, kMaxLevel);
  slab_slices_ = (std::max(slab_slices, 1) + (1 << max_level_) - 1) >> max_level_ << max_level_;
  // Every level's lattice of one slab in kSlabBytes (brick_renderer.cpp holds them together).
  auto slab_bytes = [&] {
    std::size_t floats = 0;
    for (int L = 0; L <= max_level_; ++L) {
      const glm::ivec3 d = slab_lattice_dims(L);
      floats += std::size_t(d.x) * d.y * d.z;
    }
    return floats * sizeof(float);
  };
  while (slab_slices_ > 1 && slab_bytes() > kSlabBytes) {
    if (slab_slices_ > (1 << max_level_)) {
      slab_slices_ -= 1 << max_level_;
    } else {
      --max_level_;
      slab_slices_ = 1 << max_level_;
    }
  }
  // Slab s spans slices [sS, sS + S]; the last one reaches slices − 1.
  slabs_ = std::max(1, (grid.slices() - 1 + slab_slices_ - 1) / slab_slices_);
}

BrickGrid::BrickGrid(const PerspectiveGrid& grid, const ViewParticles& p,
                     const std::vector<double>& h_eff, int slab_slices,
                     const BrickGridOptions& options)
    : BrickGrid(grid, slab_slices, options) {
  if (h_eff.size() != p.size()) throw std::invalid_argument("BrickGrid: one h per particle");
  const std::size_t bricks = std::size_t(tile_count()) * slabs_;
  const double tan_x = grid.u(grid.columns() - 0.5), tan_y = grid.v(-0.5);
  const double cols = grid.columns(), rows = grid.rows();
  const double padded_k = double(slabs_) * slab_slices_;

  // Reach of every particle: tiles and slabs (conservative, see the header).
  const std::size_t n = p.size();
  reach_.assign(n, Reach{});
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n), [&](const auto& r) {
    for (std::size_t m = r.begin(); m != r.end(); ++m) {
      const double rad = kKernelSupport * h_eff[m], z = p.z[m];
      if (!(z + rad > 0.0)) continue;
      Reach& re = reach_[m];
      if (options.particle_lod_cells > 0.0) {
        const double far =
            std::max(std::min(z + rad, grid.slice_depth(grid.slices() - 1)), grid.z_near());
        const double cells = rad / (grid.kappa() * far);
        while (re.level < max_level_ && cells > options.particle_lod_cells * double(1 << re.level))
          ++re.level;
      }
      // One index of slack, plus one level-P cell for an interpolated particle.
      const double slack = 1.0 + double(re.level > 0 ? 1 << re.level : 0);
      const double klo = z - rad > grid.z_near() ? grid.slice_of_depth(z - rad) : 0.0;
      const double khi = grid.slice_of_depth(std::max(z + rad, grid.z_near()));
      if (klo - slack > padded_k) continue;
      re.s_lo = int(std::clamp(std::floor((klo - slack) / slab_slices_), 0.0, slabs_ - 1.0));
      re.s_hi = int(std::clamp(std::floor((khi + slack) / slab_slices_), 0.0, slabs_ - 1.0));
      double lo, hi;
      double ia = -1e9, ib = 1e9, ja = -1e9, jb = 1e9;
      if (disc_slope_range(p.x[m], z, rad, lo, hi)) {
        ia = (lo / tan_x + 1.0) * 0.5 * cols - 0.5;
        ib = (hi / tan_x + 1.0) * 0.5 * cols - 0.5;
      }
      if (disc_slope_range(p.y[m], z, rad, lo, hi)) {
        ja = (1.0 - hi / tan_y) * 0.5 * rows - 0.5;  // rows grow downwards
        jb = (1.0 - lo / tan_y) * 0.5 * rows - 0.5;
      }
      tile_range(ia - (slack - 1.0), ib + (slack - 1.0), tiles_x_, re.tx0, re.tx1);
      tile_range(ja - (slack - 1.0), jb + (slack - 1.0), tiles_y_, re.ty0, re.ty1);
      if (re.tx1 < re.tx0 || re.ty1 < re.ty0) re.s_hi = re.s_lo - 1;
    }
  });

  // Smallest h per brick: per-thread minima, then reduced.
  tbb::enumerable_thread_specific<std::vector<float>> local(
      [&] { return std::vector<float>(bricks, std::numeric_limits<float>::infinity()); });
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n), [&](const auto& r) {
    std::vector<float>& hm = local.local();
    for (std::size_t m = r.begin(); m != r.end(); ++m) {
      const Reach& re = reach_[m];
      const float h = float(h_eff[m]);
      for (int s = re.s_lo; s <= re.s_hi; ++s)
        for (int ty = re.ty0; ty <= re.ty1; ++ty)
          for (int tx = re.tx0; tx <= re.tx1; ++tx) {
            float& v = hm[brick_index(tx, ty, s)];
            v = std::min(v, h);
          }
    }
  });
  h_min_.assign(bricks, std::numeric_limits<float>::infinity());
  for (const auto& hm : local)
    for (std::size_t b = 0; b < bricks; ++b) h_min_[b] = std::min(h_min_[b], hm[b]);
  set_levels();

  // Tile lists (ascending particle order) and level masks.
  offsets_.assign(std::size_t(tile_count()) + 1, 0);
  for (std::size_t m = 0; m < n; ++m) {
    Reach& re = reach_[m];
    if (re.s_hi < re.s_lo) continue;
    for (int ty = re.ty0; ty <= re.ty1; ++ty)
      for (int tx = re.tx0; tx <= re.tx1; ++tx) {
        ++offsets_[ty * tiles_x_ + tx + 1];
        for (int s = re.s_lo; s <= re.s_hi; ++s) re.mask |= 1u << levels_[brick_index(tx, ty, s)];
      }
  }
  for (int t = 0; t < tile_count(); ++t) offsets_[t + 1] += offsets_[t];
  items_.resize(offsets_.back());
  std::vector<std::uint64_t> fill(offsets_.begin(), offsets_.end() - 1);
  for (std::size_t m = 0; m < n; ++m) {
    const Reach& re = reach_[m];
    if (re.s_hi < re.s_lo) continue;
    for (int ty = re.ty0; ty <= re.ty1; ++ty)
      for (int tx = re.tx0; tx <= re.tx1; ++tx)
        items_[fill[ty * tiles_x_ + tx]++] = std::uint32_t(m);
  }
  for (const Reach& re : reach_)
    interpolated_ += re.level > 0 && (re.mask & ((1u << re.level) - 1u)) != 0;
}

void BrickGrid::set_brick_h_min(std::vector<float> h_min) {
  if (h_min.size() != std::size_t(tile_count()) * slabs_)
    throw std::invalid_argument("BrickGrid: one h_min per brick");
  h_min_ = std::move(h_min);
  set_levels();
}

// Levels: the coarsest lattice resolving h_min, then never coarser behind a non-empty brick.
void BrickGrid::set_levels() {
  levels_.assign(h_min_.size(), std::int8_t(kEmpty));
  for (int s = 0; s < slabs_; ++s) {
    const double k_end = std::min(double((s + 1) * slab_slices_), double(grid_.slices() - 1));
    const double cell =
        std::max(grid_.kappa() * grid_.slice_depth(k_end), grid_.depth_derivative(k_end));
    for (int t = 0; t < tile_count(); ++t) {
      const std::size_t b = std::size_t(s) * tile_count() + t;
      if (!std::isfinite(h_min_[b])) continue;
      int level = 0;
      while (level < max_level_ && double(2 << level) * cell <= cell_factor_ * h_min_[b]) ++level;
      if (s > 0 && levels_[b - tile_count()] != kEmpty)
        level = std::min<int>(level, levels_[b - tile_count()]);
      levels_[b] = std::int8_t(level);
    }
  }
}

std::vector<std::uint64_t> BrickGrid::bricks_per_level() const {
  std::vector<std::uint64_t> count(kMaxLevel + 1, 0);
  for (std::int8_t l : levels_)
    if (l != kEmpty) ++count[l];
  return count;
}

std::uint64_t BrickGrid::empty_bricks() const {
  return std::uint64_t(std::count(levels_.begin(), levels_.end(), std::int8_t(kEmpty)));
}

std::uint64_t BrickGrid::lattice_vertices() const {
  std::uint64_t v = 0;
  for (std::int8_t l : levels_)
    if (l != kEmpty) v += brick_vertices(l);
  return v;
}

void describe_brick_grid(const BrickGrid& bg, RenderStats& stats) {
  const PerspectiveGrid& g = bg.grid();
  nlohmann::json j;
  j["kind"] = "adaptive";
  j["bricks_per_level"] = bg.bricks_per_level();
  j["empty_bricks"] = bg.empty_bricks();
  j["bricks"] = std::uint64_t(bg.tile_count()) * bg.slabs();
  j["vertices_resampled"] = bg.lattice_vertices();
  j["full_grid_vertices"] = std::uint64_t(g.columns()) * g.rows() * g.slices();
  j["slab_slices"] = bg.slab_slices();
  j["max_level"] = bg.max_level();
  j["depth_finer"] = bg.depth_finer();
  j["interpolated_particles"] = bg.interpolated_particles();
  stats.extra["grid"] = j;
}

void describe_adaptive_frame(const BrickGrid& bg, double resample_s, double raycast_s,
                             int slabs_processed, std::uint64_t samples, RenderStats& st) {
  const PerspectiveGrid& g = bg.grid();
  st.stage_seconds["resample"] = resample_s;
  st.stage_seconds["raycast"] = raycast_s;
  st.grid_columns = g.columns();
  st.grid_rows = g.rows();
  st.grid_slices = g.slices();
  st.slabs_total = bg.slabs();
  st.slabs_processed = slabs_processed;
  st.slabs_skipped = bg.slabs() - slabs_processed;
  describe_brick_grid(bg, st);
  st.extra["samples_marched"] = samples;
}

}  // namespace sphstream::runtime
