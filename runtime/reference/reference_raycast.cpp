// dvr / iso / mixed modes of the CPU reference: the exact field at every vertex of each
// perspective-grid column (ColumnField), composited front to back as compositing.h defines.
//
// The field of a column is evaluated a slab at a time, only as far as the ray gets.
// Per segment k (vertices k, k+1): s̄ = (s_k + s_{k+1})/2 classified through the baked transfer
// function (ε = emission·α·rgb, σ = absorption·α); iso crossings at f = (v − s_k)/(s_{k+1} − s_k)
// with normals from central differences in index space mapped through J^{-T}; in mixed mode the
// segment's volume part (same s̄) is split at the crossings. With settings.coverage, segment and
// surface opacities are faded by the coverage (den) as compositing.h says. The ray stops after the
// first segment that leaves its transmittance below settings.min_transmittance.
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <stdexcept>
#include <utility>

#include "runtime/core/compositing.h"
#include "runtime/core/segment_compositing.h"
#include "runtime/core/transfer_function.h"
#include "runtime/reference/column_field.h"
#include "runtime/reference/reference_modes.h"
#include "runtime/reference/reference_renderer.h"

namespace sphstream::runtime {
namespace {

struct VolumeContext {
  const ColumnField& field;
  const ScreenBins& bins;
  const RenderSettings& s;
  const Classifier& tf;
  const ClipBox& clip;  // periodic box: the field is zero at vertices outside it

  bool outside(int i, int j, int k) const {
    return clip.enabled && !clip.contains(field.grid.vertex(i, j, k));
  }
};

// The field along one column, evaluated lazily a slab (settings.slab_slices slices) at a time as
// the ray walks down, so that slabs behind the point of early termination are never computed.
class LazyColumn {
 public:
  LazyColumn(const VolumeContext& c, int t, int i, int j, std::vector<double>& num,
             std::vector<double>& den, std::vector<double>& col)
      : c_(c), i_(i), j_(j), num_(num), den_(den), col_(col), chunk_(std::max(1, c.s.slab_slices)) {
    c.field.gather(i, j, 0, c.field.grid.slices(), c.bins.begin(t), c.bins.end(t), hits_);
  }

  double operator[](int k) {
    while (filled_ <= k) fill_next();
    return col_[k];
  }
  // Coverage C = Σ w W at slice k (0 outside the box, like the field); den holds it.
  double coverage(int k) {
    while (filled_ <= k) fill_next();
    return c_.outside(i_, j_, k) ? 0.0 : den_[k];
  }
  void fill_all() {
    while (filled_ < c_.field.grid.slices()) fill_next();
  }
  int filled() const { return filled_; }                // slices [0, filled) are evaluated
  std::uint64_t pairs() const { return hits_.size(); }  // particles meeting the ray

 private:
  void fill_next() {
    const int a = filled_, b = std::min(filled_ + chunk_, c_.field.grid.slices());
    std::fill(num_.begin() + a, num_.begin() + b, 0.0);
    std::fill(den_.begin() + a, den_.begin() + b, 0.0);
    c_.field.sum(i_, j_, a, b, hits_.data(), hits_.data() + hits_.size(), num_.data() + a,
                 den_.data() + a);
    for (int k = a; k < b; ++k)
      col_[k] = c_.outside(i_, j_, k) ? 0.0 : field_value(num_[k], den_[k], c_.field.normalize);
    filled_ = b;
  }
  const VolumeContext& c_;
  int i_, j_;
  std::vector<double>&num_, &den_, &col_;
  int chunk_, filled_ = 0;
  std::vector<ColumnField::RayHit> hits_;
};

// The field at vertex (i, j, k) of another column, from the candidate list of tile t (which
// holds every particle whose support meets the rays of the tile's pixels and their neighbours).
double vertex_value(const VolumeContext& c, int t, int i, int j, int k) {
  if (c.outside(i, j, k)) return 0.0;
  double num = 0.0, den = 0.0;
  c.field.accumulate(i, j, k, k + 1, c.bins.begin(t), c.bins.end(t), &num, &den);
  return field_value(num, den, c.field.normalize);
}

// View-space gradient at vertex (i, j, k) of column (i, j): differences in index space (central,
// one-sided at the grid's boundary) mapped through J^{-T}.
glm::dvec3 vertex_gradient(const VolumeContext& c, int t, int i, int j, int k, LazyColumn& col) {
  const PerspectiveGrid& g = c.field.grid;
  const double here = col[k];
  auto diff = [&](int idx, int size, auto&& value_at) {
    if (size < 2) return 0.0;
    if (idx == 0) return value_at(1) - here;
    if (idx == size - 1) return here - value_at(size - 2);
    return 0.5 * (value_at(idx + 1) - value_at(idx - 1));
  };
  const double gi = diff(i, g.columns(), [&](int ii) { return vertex_value(c, t, ii, j, k); });
  const double gj = diff(j, g.rows(), [&](int jj) { return vertex_value(c, t, i, jj, k); });
  const double gk = diff(k, g.slices(), [&](int kk) { return col[kk]; });
  const glm::dmat3 J = g.jacobian(i, j, k);
  return glm::inverse(glm::transpose(J)) * glm::dvec3(gi, gj, gk);
}

// Composites column (i, j); returns the last slice the ray used. Records the depth and value
// of each iso crossing it composited into *hits when given.
int cast_column(const VolumeContext& c, int t, int i, int j, LazyColumn& col, RayState& ray,
                std::vector<std::pair<double, double>>* hits = nullptr) {
  const PerspectiveGrid& g = c.field.grid;
  const bool coverage = c.field.coverage;
  const glm::dvec3 dir = glm::normalize(glm::dvec3(g.u(i), g.v(j), 1.0));
  std::vector<IsoCrossing> crossings;
  int last = 0;
  for (int k = 0; k + 1 < g.slices(); ++k) {
    const SegmentEnds e{col[k], col[k + 1], coverage ? col.coverage(k) : 1.0,
                        coverage ? col.coverage(k + 1) : 1.0, g.segment_length(i, j, k)};
    glm::dvec3 ga, gb;
    bool have_gradients = false;
    composite_ray_segment(
        ray, c.s, c.tf, coverage, e, dir, crossings,
        [&](double f) {
          if (!have_gradients) {
            ga = vertex_gradient(c, t, i, j, k, col);
            gb = vertex_gradient(c, t, i, j, k + 1, col);
            have_gradients = true;
          }
          return (1.0 - f) * ga + f * gb;
        },
        [&](double f, double value) {
          if (hits) hits->emplace_back(c.field.z[k] + f * (c.field.z[k + 1] - c.field.z[k]), value);
        });
    last = k + 1;
    if (ray.transmittance < c.s.min_transmittance) break;
  }
  return last;
}

bool check_weights(const Frame& frame) {
  const bool normalize = frame.settings.field.normalize;
  if (normalize && frame.particles.w.size() != frame.particles.size())
    throw std::invalid_argument("reference renderer: normalising needs the particles' weights w");
  return normalize;
}

// Everything a frame's rays share: the grid, widened h, tile bins, slice depths, baked TF.
struct VolumeSetup {
  explicit VolumeSetup(const Frame& frame)
      : s(frame.settings),
        grid(frame.view, frame.depth.z_near, frame.depth.z_far, 0, 0, frame.depth.z_uniform),
        h(widened_smoothing(frame.particles, grid.kappa(), s.min_h_cells)),
        bins(grid_rays(grid), frame.particles, support_radii(h), 1),
        field(frame.particles, h, grid, s.kernel, check_weights(frame),
              s.coverage && frame.particles.w.size() == frame.particles.size()),
        tf(s),
        ctx{field, bins, s, tf, frame.particles.clip} {}
  int tile_of(int i, int j) const {
    return (j / ScreenBins::kTile) * bins.tiles_x() + i / ScreenBins::kTile;
  }

  const RenderSettings& s;
  PerspectiveGrid grid;
  std::vector<double> h;
  ScreenBins bins;
  ColumnField field;
  Classifier tf;
  VolumeContext ctx;
};

}  // namespace

RenderResult render_volume_reference(const Frame& frame) {
  using Clock = std::chrono::steady_clock;
  const auto t_setup = Clock::now();
  const VolumeSetup setup(frame);
  const auto t_cast = Clock::now();
  const PerspectiveGrid& grid = setup.grid;
  const ScreenBins& bins = setup.bins;
  const RenderSettings& s = frame.settings;
  RenderResult result;
  result.image = Image(grid.columns(), grid.rows(), 4);
  std::atomic<std::uint64_t> pairs{0};
  std::atomic<int> deepest{0};

  tbb::parallel_for(0, bins.tile_count(), [&](int t) {
    std::vector<double> num(grid.slices()), den(grid.slices()), col(grid.slices());
    const PixelRect tile = bins.tile_rect(t);
    std::uint64_t tile_pairs = 0;
    int tile_deepest = 0;  // slices evaluated on the deepest ray
    for (int j = tile.j0; j <= tile.j1; ++j)
      for (int i = tile.i0; i <= tile.i1; ++i) {
        LazyColumn column(setup.ctx, t, i, j, num, den, col);
        RayState ray;
        cast_column(setup.ctx, t, i, j, column, ray);
        tile_pairs += column.pairs();
        tile_deepest = std::max(tile_deepest, column.filled());
        result.image.at(i, j, 0) = float(ray.r);
        result.image.at(i, j, 1) = float(ray.g);
        result.image.at(i, j, 2) = float(ray.b);
        result.image.at(i, j, 3) = float(1.0 - ray.transmittance);
      }
    pairs += tile_pairs;
    int prev = deepest.load();
    while (prev < tile_deepest && !deepest.compare_exchange_weak(prev, tile_deepest)) {
    }
  });

  RenderStats& st = result.stats;
  st.stage_seconds["setup"] = std::chrono::duration<double>(t_cast - t_setup).count();
  st.stage_seconds["raycast"] = std::chrono::duration<double>(Clock::now() - t_cast).count();
  st.grid_columns = grid.columns();
  st.grid_rows = grid.rows();
  st.grid_slices = grid.slices();
  st.slabs_total = grid.slab_count(std::max(1, s.slab_slices));
  // A slab counts as processed when some ray evaluated it.
  const int slab = std::max(1, s.slab_slices);
  st.slabs_processed = std::min(st.slabs_total, (deepest.load() + slab - 1) / slab);
  st.slabs_skipped = st.slabs_total - st.slabs_processed;
  st.extra["particle_ray_pairs"] = std::uint64_t(pairs);
  return result;
}

ReferenceRay reference_trace_ray(const Frame& frame, int i, int j) {
  ReferenceRay out;
  if (frame.depth.empty || frame.particles.size() == 0) return out;
  const VolumeSetup setup(frame);
  if (i < 0 || j < 0 || i >= setup.grid.columns() || j >= setup.grid.rows())
    throw std::invalid_argument("reference_trace_ray: pixel outside the image");
  const int n = setup.grid.slices(), t = setup.tile_of(i, j);
  std::vector<double> num(n), den(n);
  out.samples.resize(n);
  LazyColumn column(setup.ctx, t, i, j, num, den, out.samples);
  RayState ray;
  std::vector<std::pair<double, double>> hits;
  out.last_slice = cast_column(setup.ctx, t, i, j, column, ray, &hits);
  column.fill_all();
  out.r = ray.r;
  out.g = ray.g;
  out.b = ray.b;
  out.transmittance = ray.transmittance;
  for (const auto& [z, v] : hits) {
    out.hit_depths.push_back(z);
    out.hit_values.push_back(v);
  }
  return out;
}

}  // namespace sphstream::runtime
