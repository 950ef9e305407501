// Slab pipeline: candidate selection, GPU resampling and ray casting (see slab_renderer.h).
#include "runtime/gl/slab_renderer.h"

#include <glm/glm.hpp>

#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>

#include "runtime/core/stage_timer.h"
#include "runtime/gl/particle_window.h"
#include "runtime/gl/slab_march.h"
#include "runtime/gl/volume_uniforms.h"

namespace sphstream::runtime::gl {

namespace {

// Particles whose support meets [z_near, z_last], sorted by the front of their support.
struct SlabParticles {
  std::vector<float> pos_h;    // 4 per particle: view x, y, z, h_eff (widened with the grid's κ)
  std::vector<float> weights;  // 2 per particle: q, w (w = 0 unless normalising or coverage)
  std::vector<double> zmin;    // z − 2h_eff, ascending
  std::vector<double> zmax_prefix;  // running maximum of z + 2h_eff
  std::size_t size() const { return zmin.size(); }

  // [lo, hi): every particle whose support overlaps (za, zb) lies in it.
  std::pair<std::size_t, std::size_t> candidates(double za, double zb) const {
    const std::size_t hi = std::lower_bound(zmin.begin(), zmin.end(), zb) - zmin.begin();
    const std::size_t lo =
        std::upper_bound(zmax_prefix.begin(), zmax_prefix.begin() + hi, za) - zmax_prefix.begin();
    return {lo, std::max(lo, hi)};
  }
};

// Whether the slab buffers accumulate the denominator Σ w W: normalising, or the coverage.
bool with_denominator(const Frame& frame) {
  const RenderSettings& s = frame.settings;
  return (s.field.normalize || s.coverage) && !frame.particles.w.empty();
}

// Particles of slices [k_lo, k_hi] in classes c = 2·level + large (is_large). A level-L class also
// takes the particles meeting the lattice's extra layer, up to slice k_hi + 2^L.
std::vector<SlabParticles> prepare_particles(const Frame& frame, const PerspectiveGrid& grid,
                                             int k_lo, int k_hi) {
  const ViewParticles& p = frame.particles;
  const bool denominator = with_denominator(frame);
  const double max_cells = frame.settings.resample_max_radius_cells;
  const std::size_t n = p.size();
  std::vector<double> h(n);
  std::vector<std::uint8_t> cls(n);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n), [&](const auto& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      h[i] = widened_h(p.h[i], p.z[i], grid.kappa(), frame.settings.min_h_cells);
      const int level = slab_level_of(p.z[i], h[i], grid, max_cells);
      cls[i] = std::uint8_t(2 * level + int(is_large_support(p.z[i], h[i], grid, level)));
    }
  });
  const int classes = kSlabClasses;
  std::vector<double> z_hi(classes);
  for (int c = 0; c < classes; ++c) z_hi[c] = grid.slice_depth(k_hi + (c >= 2 ? 1 << (c / 2) : 0));
  const double z_lo = grid.slice_depth(k_lo);
  std::vector<std::vector<std::pair<double, std::uint32_t>>> order(classes);
  for (std::size_t i = 0; i < n; ++i)
    if (p.z[i] + 2.0 * h[i] > z_lo && p.z[i] - 2.0 * h[i] < z_hi[cls[i]])
      order[cls[i]].emplace_back(p.z[i] - 2.0 * h[i], std::uint32_t(i));
  std::vector<SlabParticles> out(classes);
  for (int c = 0; c < classes; ++c) {
    auto& o = order[c];
    tbb::parallel_sort(o.begin(), o.end());
    SlabParticles& s = out[c];
    const std::size_t m = o.size();
    s.pos_h.resize(4 * m);
    s.weights.resize(2 * m);
    s.zmin.resize(m);
    s.zmax_prefix.resize(m);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, m), [&](const auto& r) {
      for (std::size_t k = r.begin(); k != r.end(); ++k) {
        const std::uint32_t i = o[k].second;
        pack_particle(p, h, i, denominator, k, s.pos_h.data(), s.weights.data());
        s.zmin[k] = o[k].first;
        s.zmax_prefix[k] = p.z[i] + 2.0 * h[i];
      }
    });
    for (std::size_t k = 1; k < m; ++k)
      s.zmax_prefix[k] = std::max(s.zmax_prefix[k], s.zmax_prefix[k - 1]);
  }
  return out;
}

// A class's particles as the host prepared them, uploaded through a window.
class HostSlabClass : public SlabClass {
 public:
  HostSlabClass(RenderContext& rc, const SlabParticles& p, int level, bool large)
      : SlabClass(level, large),
        p_(p),
        window_(std::vector<HostArray>{{0, 4, p.pos_h.data()}, {1, 2, p.weights.data()}}, p.size(),
                &rc.tally(), large ? 65535 : ParticleWindow::kMaxCapacity) {}
  std::size_t size() const override { return p_.size(); }
  std::pair<std::size_t, std::size_t> candidates(int ka, int kb) const override {
    return p_.candidates(grid_depth(ka), grid_depth(kb));
  }
  std::size_t capacity() const override { return window_.capacity(); }
  std::size_t bind(std::size_t a, std::size_t b) override { return window_.bind(a, b); }
  double upload_seconds() const override { return window_.upload_seconds(); }
  std::size_t uploaded_particles() const override { return window_.uploaded_particles(); }
  void set_grid(const PerspectiveGrid& grid) { grid_ = &grid; }

 private:
  double grid_depth(int k) const { return grid_->slice_depth(k); }
  const SlabParticles& p_;
  ParticleWindow window_;
  const PerspectiveGrid* grid_ = nullptr;
};

// The host classes over prepared particles (empty classes included: the resampler skips them).
std::vector<std::unique_ptr<HostSlabClass>> host_classes(RenderContext& rc,
                                                         const std::vector<SlabParticles>& p,
                                                         const PerspectiveGrid& grid) {
  std::vector<std::unique_ptr<HostSlabClass>> out;
  for (std::size_t c = 0; c < p.size(); ++c) {
    if (p[c].size() == 0) continue;
    out.push_back(std::make_unique<HostSlabClass>(rc, p[c], int(c / 2), c % 2 == 1));
    out.back()->set_grid(grid);
  }
  return out;
}

std::vector<SlabClass*> pointers(const std::vector<std::unique_ptr<HostSlabClass>>& classes) {
  std::vector<SlabClass*> out;
  for (const auto& c : classes) out.push_back(c.get());
  return out;
}

}  // namespace

GridSamples resample_slices(RenderContext& rc, const Frame& frame, const PerspectiveGrid& grid,
                            int k0, int k1) {
  if (!(0 <= k0 && k0 < k1 && k1 <= grid.slices()))
    throw std::invalid_argument("resample_slices: need 0 <= k0 < k1 <= slices");
  GridSamples out;
  out.k0 = k0, out.k1 = k1, out.columns = grid.columns(), out.rows = grid.rows();
  const std::size_t per_slice = std::size_t(grid.columns()) * grid.rows();
  out.numerator.assign(per_slice * (k1 - k0), 0.0);
  const bool normalize = frame.settings.field.normalize && !frame.particles.w.empty();
  if (normalize) out.denominator.assign(out.numerator.size(), 0.0);
  const std::vector<SlabParticles> prepared = prepare_particles(frame, grid, k0, k1 - 1);
  const auto classes = host_classes(rc, prepared, grid);
  const int step = slab_slices_for(rc, grid, k1 - k0, 0);
  SlabResampler resampler(rc, frame.settings, !frame.particles.w.empty(), frame.particles.clip,
                          grid, pointers(classes), step);
  std::vector<float> buf(per_slice * step);
  for (int k = k0; k < k1; k += step) {
    const int held = std::min(step, k1 - k);
    resampler.resample(k, held);
    const std::size_t n = per_slice * held, at = per_slice * (k - k0);
    glGetNamedBufferSubData(resampler.num(), 0, GLsizeiptr(n * sizeof(float)), buf.data());
    std::copy(buf.begin(), buf.begin() + n, out.numerator.begin() + at);
    if (normalize) {
      glGetNamedBufferSubData(resampler.den(), 0, GLsizeiptr(n * sizeof(float)), buf.data());
      std::copy(buf.begin(), buf.begin() + n, out.denominator.begin() + at);
    }
  }
  rc.egl().check("resample_slices");
  return out;
}

Image render_slabs(RenderContext& rc, const Frame& frame, RenderStats& stats) {
  const Camera& cam = frame.view.camera();
  Image image(cam.width, cam.height, 4);
  if (frame.depth.empty || frame.particles.size() == 0) return image;
  const RenderSettings s = resolve_settings(frame.settings, frame.particles, frame.depth);
  const Frame resolved{frame.view, frame.particles, frame.depth, s, frame.world};
  const PerspectiveGrid grid(frame.view, frame.depth.z_near, frame.depth.z_far, 0, 0,
                             frame.depth.z_uniform);
  SlabMarch march = plan_slabs(rc, grid, s, stats);

  auto t0 = Clock::now();
  const std::vector<SlabParticles> prepared =
      prepare_particles(resolved, grid, 0, grid.slices() - 1);
  stats.stage_seconds["sort"] = seconds_since(t0);
  std::size_t large = 0;
  nlohmann::json per_level = nlohmann::json::array();
  for (std::size_t c = 0; c < prepared.size(); c += 2) {
    large += prepared[c + 1].size();
    per_level.push_back(prepared[c].size() + prepared[c + 1].size());
  }
  stats.extra["large_particles"] = large;
  stats.extra["lod_particles"] = per_level;  // particles prepared per level of detail

  t0 = Clock::now();
  const auto classes = host_classes(rc, prepared, grid);
  SlabResampler resampler(rc, s, !frame.particles.w.empty(), frame.particles.clip, grid,
                          pointers(classes), march.slab_slices + march.halo);
  SlabCaster caster(rc, s, grid, resampler.normalize(), s.coverage && resampler.denominator());
  glFinish();
  const double setup = seconds_since(t0);
  for (int slab = 0; slab < march.slabs(); ++slab)
    if (!march.march(resampler, caster, slab, stats)) break;
  rc.egl().check("slab rendering");

  t0 = Clock::now();
  caster.read(image);
  stats.stage_seconds["readback"] = seconds_since(t0);
  stats.stage_seconds["upload"] = resampler.upload_seconds();
  stats.extra["uploaded_bytes"] = resampler.uploaded_bytes();  // as resident_slabs.h reports
  stats.stage_seconds["setup"] = setup;
  stats.stage_seconds["resample"] = march.resample_seconds - resampler.upload_seconds();
  stats.stage_seconds["raycast"] = march.raycast_seconds;
  return image;
}

}  // namespace sphstream::runtime::gl
