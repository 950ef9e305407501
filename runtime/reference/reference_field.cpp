// The exact field of the CPU reference: per column (ColumnField), at a point (reference_field),
// and on whole slabs of the perspective grid (reference_resample).
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <stdexcept>

#include "runtime/reference/column_field.h"
#include "runtime/reference/reference_renderer.h"

namespace sphstream::runtime {

std::vector<double> support_radii(const std::vector<double>& h_eff) {
  std::vector<double> r(h_eff.size());
  for (std::size_t n = 0; n < h_eff.size(); ++n) r[n] = kKernelSupport * h_eff[n];
  return r;
}

ScreenRays grid_rays(const PerspectiveGrid& grid) {
  return {grid.columns(), grid.rows(), grid.u(grid.columns() - 0.5), grid.v(-0.5)};
}

ColumnField::ColumnField(const ViewParticles& p, const std::vector<double>& h_eff,
                         const PerspectiveGrid& g, KernelType k, bool norm, bool cov)
    : grid(g),
      z([&] {
        std::vector<double> d(g.slices());
        for (int s = 0; s < g.slices(); ++s) d[s] = g.slice_depth(s);
        return d;
      }()),
      kernel(k),
      normalize(norm),
      coverage(cov),
      particles(p.size()) {
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, p.size()), [&](const auto& r) {
    for (std::size_t n = r.begin(); n != r.end(); ++n) {
      const double h = h_eff[n], rad = kKernelSupport * h;
      FieldParticle& f = particles[n];
      f = {p.x[n], p.y[n], p.z[n], h, p.q[n], denominator() ? p.w[n] : 0.0, 0, -1};
      const double lo = p.z[n] - rad, hi = p.z[n] + rad;
      if (hi > 0.0) {
        // One slice of slack each side against rounding (the kernel vanishes there anyway).
        f.k_lo = lo > 0.0 ? std::max(0, int(std::ceil(g.slice_of_depth(lo))) - 1) : 0;
        f.k_hi = std::min(g.slices() - 1, int(std::floor(g.slice_of_depth(hi))) + 1);
      }
    }
  });
}

std::vector<double> slab_support_radii(const ColumnField& field, int k0, int k1) {
  std::vector<double> r(field.particles.size());
  for (std::size_t n = 0; n < r.size(); ++n) {
    const FieldParticle& f = field.particles[n];
    r[n] = (f.k_hi >= k0 && f.k_lo < k1) ? kKernelSupport * f.h : -1.0;
  }
  return r;
}

void ColumnField::gather(int i, int j, int k0, int k1, const std::uint32_t* first,
                         const std::uint32_t* last, std::vector<RayHit>& hits) const {
  hits.clear();
  const glm::dvec3 d{grid.u(i), grid.v(j), 1.0};  // vertex(i, j, k) = z_k · d
  const double len = glm::length(d);
  const glm::dvec3 dir = d / len;
  for (const std::uint32_t* it = first; it != last; ++it) {
    const FieldParticle& f = particles[*it];
    if (f.k_hi < k0 || f.k_lo >= k1) continue;
    const glm::dvec3 c{f.x, f.y, f.z};
    const double r = kKernelSupport * f.h;
    const double s0 = glm::dot(c, dir);  // arc length of the closest approach
    const glm::dvec3 off = c - s0 * dir;
    const double R2 = glm::dot(off, off);
    if (R2 >= r * r) continue;
    // Depths where the ray is inside the support, widened by one slice against rounding (the
    // kernel is zero there anyway).
    const double half = std::sqrt(r * r - R2);
    const double z_lo = (s0 - half) / len, z_hi = (s0 + half) / len;
    if (!(z_hi > 0.0)) continue;
    const int ka = z_lo > 0.0 ? int(std::ceil(grid.slice_of_depth(z_lo))) - 1 : k0;
    const int kb = int(std::floor(grid.slice_of_depth(z_hi))) + 1;
    RayHit h{*it, std::max({ka, k0, f.k_lo}), std::min({kb, k1 - 1, f.k_hi})};
    if (h.k_lo <= h.k_hi) hits.push_back(h);
  }
}

void ColumnField::sum(int i, int j, int k0, int k1, const RayHit* first, const RayHit* last,
                      double* num, double* den) const {
  const glm::dvec3 d{grid.u(i), grid.v(j), 1.0};
  for (const RayHit* it = first; it != last; ++it) {
    const FieldParticle& f = particles[it->n];
    const glm::dvec3 c{f.x, f.y, f.z};
    const double inv_h = 1.0 / f.h, inv_h3 = inv_h * inv_h * inv_h;
    const int ka = std::max(it->k_lo, k0), kb = std::min(it->k_hi, k1 - 1);
    for (int k = ka; k <= kb; ++k) {
      const glm::dvec3 e = z[k] * d - c;
      const double W = kernel_w(kernel, std::sqrt(glm::dot(e, e)) * inv_h) * inv_h3;
      num[k - k0] += f.q * W;
      if (denominator()) den[k - k0] += f.w * W;
    }
  }
}

std::uint64_t ColumnField::accumulate(int i, int j, int k0, int k1, const std::uint32_t* first,
                                      const std::uint32_t* last, double* num, double* den) const {
  thread_local std::vector<RayHit> hits;
  gather(i, j, k0, k1, first, last, hits);
  sum(i, j, k0, k1, hits.data(), hits.data() + hits.size(), num, den);
  return hits.size();
}

double reference_field(const ViewParticles& p, const RenderSettings& settings, double kappa,
                       glm::dvec3 x, double* denominator) {
  double num = 0.0, den = 0.0;
  const bool with_w = p.w.size() == p.size();
  for (std::size_t n = 0; n < p.size(); ++n) {
    const double h = widened_h(p.h[n], p.z[n], kappa, settings.min_h_cells);
    const double W =
        kernel_W(settings.kernel, glm::length(x - glm::dvec3(p.x[n], p.y[n], p.z[n])), h);
    num += p.q[n] * W;
    if (with_w) den += p.w[n] * W;
  }
  if (denominator) *denominator = den;
  return num;
}

GridSamples reference_resample(const Frame& frame, const PerspectiveGrid& grid, int k0, int k1) {
  if (!(0 <= k0 && k0 <= k1 && k1 <= grid.slices()))
    throw std::invalid_argument("reference_resample: slice range outside the grid");
  const ViewParticles& p = frame.particles;
  const bool normalize = frame.settings.field.normalize;
  if (normalize && p.w.size() != p.size())
    throw std::invalid_argument("reference_resample: normalising needs the particles' weights w");
  GridSamples out;
  out.k0 = k0;
  out.k1 = k1;
  out.columns = grid.columns();
  out.rows = grid.rows();
  const std::size_t count = std::size_t(k1 - k0) * grid.rows() * grid.columns();
  out.numerator.assign(count, 0.0);
  if (normalize) out.denominator.assign(count, 0.0);
  if (k1 == k0 || p.size() == 0) return out;

  const std::vector<double> h = widened_smoothing(p, grid.kappa(), frame.settings.min_h_cells);
  const ColumnField field(p, h, grid, frame.settings.kernel, normalize);
  // Only the particles whose support reaches the slab are binned.
  const ScreenBins bins(grid_rays(grid), p, slab_support_radii(field, k0, k1), 1);
  const std::size_t plane = std::size_t(grid.rows()) * grid.columns();

  tbb::parallel_for(0, bins.tile_count(), [&](int t) {
    std::vector<double> num(k1 - k0), den(k1 - k0);
    const PixelRect tile = bins.tile_rect(t);
    for (int j = tile.j0; j <= tile.j1; ++j)
      for (int i = tile.i0; i <= tile.i1; ++i) {
        std::fill(num.begin(), num.end(), 0.0);
        std::fill(den.begin(), den.end(), 0.0);
        field.accumulate(i, j, k0, k1, bins.begin(t), bins.end(t), num.data(), den.data());
        const std::size_t base = out.index(i, j, k0);
        for (int k = 0; k < k1 - k0; ++k) {
          out.numerator[base + k * plane] = num[k];
          if (normalize) out.denominator[base + k * plane] = den[k];
        }
      }
  });
  return out;
}

}  // namespace sphstream::runtime
