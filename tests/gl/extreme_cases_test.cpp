// Extreme inputs in the column mode, on all three renderers (gl, cpu, reference), against answers
// that do not come from any of them: the kernel's line integral from LineIntegralTable (adaptive
// Gauss–Legendre in double, 1e-9 of f(0)) for coincident particles, the same scene without its
// offset for coordinates far from the origin, and the reference where smoothing lengths and
// depths span many decades.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>

#include "gl_fixture.h"
#include "runtime/core/line_integral.h"
#include "runtime/cpu/cpu_renderer.h"
#include "runtime/reference/reference_renderer.h"

namespace sphstream::test {
namespace {

void add(formats::ParticleBatch& b, double x, double y, double z, double h, double m) {
  b.x.push_back(x);
  b.y.push_back(y);
  b.z.push_back(z);
  b.h.push_back(h);
  b.mass.push_back(m);
}

// 1000 particles at one point are one particle of 1000 times the mass: every pixel must equal
// M f(R/h)/h² of the pixel ray's distance R (widening off; the support is 18 pixels wide). Float
// accumulation of 1000 equal terms errs by up to ~1000 ulp in the worst order, ~100 ulp
// (7.5e-6 measured) in practice; the tables' linear interpolation by 1e-7 of f(0): bound 1e-5
// without LOD. With the default 16 px the support is drawn on level 1 (radius ≈ 9 level
// pixels) and upsampled: one isolated footprint is the level of detail's worst case (nothing
// averages its interpolation error), measured 1.9e-4 with the degree-7 Lagrange upsampling of
// column_splats.h (1.9e-3 with the cubic convolution before it, 1.9e-2 with bilinear, issue
// #9's 2.3e-2): bound 5e-4.
TEST(ExtremeCases, CoincidentParticlesAddUpToOne) {
  formats::ParticleBatch b;
  const double h = 0.25, total = 2.0;
  for (int n = 0; n < 1000; ++n) add(b, 0.1, -0.05, 0.0, h, total / 1000.0);
  const runtime::Camera cam = make_camera(96, 96, {0, 0, 5}, {0, 0, 0}, 30.0);
  const auto& table = runtime::LineIntegralTable::get(runtime::KernelType::CubicSplineM4);
  for (const double lod : {0.0, 16.0}) {
    runtime::RenderSettings s = column_settings(lod);
    s.min_h_cells = 0.0;
    auto f = prepare(b, cam, s);
    runtime::Image expected(cam.width, cam.height, 1);
    const glm::dvec3 c = f->view.to_view({0.1, -0.05, 0.0});
    for (int j = 0; j < cam.height; ++j)
      for (int i = 0; i < cam.width; ++i) {
        const glm::dvec3 d = glm::normalize(f->view.pixel_ray(i, j));
        const double R = glm::length(c - glm::dot(c, d) * d);
        expected.at(i, j) = float(total * table.full(R / h) / (h * h));
      }
    for (const Rendered& r : render_all(*f)) {
      const ImageDiff d = compare(r.image, expected);
      std::printf("1000 coincident, LOD %g, %s: rel. L2 %.3g vs the line integral\n", lod, r.name,
                  d.rel_l2);
      const bool exact = lod == 0.0 || std::string(r.name) == "reference";
      EXPECT_LT(d.rel_l2, exact ? 1e-5 : 5e-4) << r.name << " LOD " << lod;
    }
  }
}

// The same particle cut by the image's border, its centre just inside the right edge and near
// the top-right corner: with the default 16 px it lies on level 1, whose margin beyond the image
// (column_splats.h's level_margin) holds the rest of its footprint, so the upsampling near the
// edge reads its true samples. Measured (rel. L2 against the in-image line integral): gl and
// cpu 1.75e-4 at the edge, 1.4e-4 at the corner, as inside (1.9e-4); with the level clamped at
// the edge they were 1.2e-2 and 1.9e-2. Bound 5e-4, the interior one's.
TEST(ExtremeCases, FootprintCutByTheBorderErrsAsInside) {
  const double h = 0.25, total = 2.0;
  const runtime::Camera cam = make_camera(96, 96, {0, 0, 5}, {0, 0, 0}, 30.0);
  const auto& table = runtime::LineIntegralTable::get(runtime::KernelType::CubicSplineM4);
  // The image's half-width at z = 0 is 5 tan 15° = 1.34: the support (radius 0.5) crosses it.
  for (const glm::dvec3 at : {glm::dvec3(1.25, -0.05, 0.0), glm::dvec3(1.2, 1.25, 0.0)}) {
    formats::ParticleBatch b;
    add(b, at.x, at.y, at.z, h, total);
    runtime::RenderSettings s = column_settings(16.0);
    s.min_h_cells = 0.0;
    auto f = prepare(b, cam, s);
    runtime::Image expected(cam.width, cam.height, 1);
    const glm::dvec3 c = f->view.to_view(at);
    for (int j = 0; j < cam.height; ++j)
      for (int i = 0; i < cam.width; ++i) {
        const glm::dvec3 d = glm::normalize(f->view.pixel_ray(i, j));
        const double R = glm::length(c - glm::dot(c, d) * d);
        expected.at(i, j) = float(total * table.full(R / h) / (h * h));
      }
    const runtime::RenderResult results[] = {gl_renderer().render(f->frame()),
                                             runtime::cpu::CpuRenderer().render(f->frame())};
    for (const runtime::RenderResult& r : results) {
      const char* name = r.stats.backend.c_str();
      ASSERT_EQ(r.stats.extra["splat_levels"].get<int>(), 2) << name;  // on level 1
      const ImageDiff d = compare(r.image, expected);
      std::printf("cut by the border at (%g, %g), %s: rel. L2 %.3g vs the line integral\n", at.x,
                  at.y, name, d.rel_l2);
      EXPECT_LT(d.rel_l2, 5e-4) << name << " at " << at.x << ", " << at.y;
    }
  }
}

// A Plummer sphere moved 10⁹ away from the origin, the camera with it: view space is made in
// double, so every renderer must draw the same image as without the offset (positions keep
// 1e9·2^-52 ≈ 2e-7 absolute, 1e-6 of the smallest h here). Bound 1e-5 rel. L2.
TEST(ExtremeCases, CoordinatesOffsetByABillion) {
  const formats::ParticleBatch& near = plummer(5000);
  formats::ParticleBatch far = near;
  const double offset = 1e9;
  for (std::size_t n = 0; n < far.size(); ++n) {
    far.x[n] += offset;
    far.y[n] -= offset;
    far.z[n] += 0.5 * offset;
  }
  const glm::dvec3 shift(offset, -offset, 0.5 * offset);
  const runtime::Camera a = make_camera(96, 96, {0.5, 0.3, 6}, {0, 0, 0});
  const runtime::Camera b = make_camera(96, 96, a.eye + shift, a.look_at + shift);
  auto fa = prepare(near, a, column_settings(16.0));
  auto fb = prepare(far, b, column_settings(16.0));
  const auto ra = render_all(*fa), rb = render_all(*fb);
  for (std::size_t k = 0; k < ra.size(); ++k) {
    const ImageDiff d = compare(rb[k].image, ra[k].image);
    std::printf("offset 1e9, %s: rel. L2 %.3g against the scene at the origin\n", ra[k].name,
                d.rel_l2);
    EXPECT_LT(d.rel_l2, 1e-5) << ra[k].name;
  }
}

// Smoothing lengths spanning 10⁶ in one view (a cloud of tiny particles inside one huge one, and
// huge particles reaching the eye) and depths spanning 10⁸ (near 10⁻³, far 10⁵): gl and cpu
// against the reference. LOD off, both evaluate the same integrals in float (bound 1e-4, as for
// clipped supports in the Column tests); with the default LOD, the LOD's 1e-3 is met as well.
TEST(ExtremeCases, SmoothingLengthsAndDepthsOverManyDecades) {
  formats::ParticleBatch b;
  const formats::ParticleBatch& cloud = plummer(4000);
  for (std::size_t n = 0; n < cloud.size(); ++n)  // h ~ 1e-2 … 1e-1
    add(b, cloud.x[n], cloud.y[n], cloud.z[n], cloud.h[n], cloud.mass[n]);
  add(b, 0.0, 0.0, 0.0, 1e4, 1e6);     // a huge particle containing eye and cloud
  add(b, 3.0, 2.0, -4.0e4, 2e3, 1e5);  // another far behind, 4e4 away
  add(b, 0.2, 0.1, 5.9, 2e-3, 1e-6);   // a tiny one just in front of the eye
  runtime::Camera cam = make_camera(96, 96, {0, 0, 6}, {0, 0, 0}, 50.0);
  cam.z_near = 1e-3;
  cam.z_far = 1e5;
  for (const double lod : {0.0, 16.0}) {
    auto f = prepare(b, cam, column_settings(lod));
    const auto r = render_all(*f);
    for (int k = 0; k < 2; ++k) {
      const ImageDiff d = compare(r[k].image, r[2].image);
      std::printf("h over 1e6, depths over 1e8, LOD %g, %s: rel. L2 %.3g, max of peak %.3g\n", lod,
                  r[k].name, d.rel_l2, d.max_rel_peak);
      EXPECT_LT(d.rel_l2, lod == 0.0 ? 1e-4 : 1e-3) << r[k].name << " LOD " << lod;
    }
  }
}

// Particles far below a cell (h = 1e-9, 1e-7 of a pixel's footprint; 2000 in a disc facing the
// camera at depth z0) are widened to min_h_cells = 1 cell and must keep their mass: the image's
// integral over the plane z = z0, Σ_pixels col·cosθ·(κ z0)² (a pixel's footprint on that plane is
// (κ z0)² in tangent coordinates; the ray crosses the sheet at θ, its column 1/cosθ the normal
// one), is the total mass. Before the depth range was fitted to the widened supports it clipped
// them to their own 4e-9 and the image was black. What is left is the lattice sum's error for a
// kernel a pixel wide, which varies with each particle's sub-pixel phase (by the kernel's Fourier
// transform at the pixel frequency, ~1e-5 of its mass for M4) and averages out over 2000 random
// phases: measured 5e-7 to 6e-7 on all three renderers with and without LOD, bound 1e-4.
TEST(ExtremeCases, ParticlesFarBelowACellKeepTheirMass) {
  formats::ParticleBatch b;
  const double z0 = 5.0, m = 1e-3;
  std::uint64_t state = 12345;
  auto uniform = [&] {  // a fixed LCG: the same particles on every platform
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return double(state >> 11) * 0x1.0p-53;
  };
  for (int n = 0; n < 2000; ++n) {
    const double r = 0.3 * std::sqrt(uniform()), phi = 2.0 * std::numbers::pi * uniform();
    add(b, r * std::cos(phi), r * std::sin(phi), 0.0, 1e-9, m);
  }
  const runtime::Camera cam = make_camera(128, 128, {0, 0, z0}, {0, 0, 0}, 10.0);
  for (const double lod : {0.0, 16.0}) {
    auto f = prepare(b, cam, column_settings(lod));
    const double kappa = 2.0 * std::tan(0.5 * 10.0 * std::numbers::pi / 180.0) / cam.height;
    for (const Rendered& r : render_all(*f)) {
      double mass = 0.0;
      for (int j = 0; j < cam.height; ++j)
        for (int i = 0; i < cam.width; ++i) {
          const glm::dvec3 d = f->view.pixel_ray(i, j);  // (u, v, 1) up to orientation
          const double cos_theta = 1.0 / glm::length(d / std::fabs(d.z));
          mass += r.image.at(i, j) * cos_theta * (kappa * z0) * (kappa * z0);
        }
      const double err = std::fabs(mass / (2000 * m) - 1.0);
      std::printf("2000 particles of h = 1e-7 cells, LOD %g, %s: mass off by %.3g\n", lod, r.name,
                  err);
      EXPECT_LT(err, 1e-4) << r.name << " LOD " << lod;
    }
  }
}

}  // namespace
}  // namespace sphstream::test
