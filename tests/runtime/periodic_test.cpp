// Periodic boxes (runtime/core/periodic.h): which box a BoxSize describes, the images a particle
// near faces, edges and corners gets, the ray-box interval, and the column density of a uniform
// periodic medium: with images and clipping every ray sees ρ × (its length inside the box),
// including the rays that enter or leave through the side faces.
#include <gtest/gtest.h>

#include <cmath>

#include "runtime/core/kernel.h"
#include "runtime/core/periodic.h"
#include "runtime/core/render_settings.h"
#include "runtime/reference/reference_renderer.h"

namespace sphstream::runtime {
namespace {

// n³ particles on the cell centres of the unit box: spacing Δ = 1/n, h = 1.3Δ, m = ρΔ³.
formats::ParticleBatch lattice(int n, double rho) {
  const double d = 1.0 / n;
  formats::ParticleBatch b;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        b.x.push_back((i + 0.5) * d), b.y.push_back((j + 0.5) * d), b.z.push_back((k + 0.5) * d);
        b.h.push_back(1.3 * d), b.mass.push_back(rho * d * d * d), b.density.push_back(rho);
      }
  return b;
}

TEST(Periodic, LocatesTheBoxFromThePositions) {
  EXPECT_EQ(locate_periodic_box(10.0, {0.1, 0.2, 0.0}, {9.9, 10.0, 5.0}).lo, glm::dvec3(0.0));
  EXPECT_EQ(locate_periodic_box(1.0, {-0.5, -0.4, -0.3}, {0.49, 0.5, 0.1}).lo, glm::dvec3(-0.5));
  EXPECT_FALSE(locate_periodic_box(1.0, {0.0, 0.0, 0.0}, {1.5, 0.5, 0.5}).enabled());
  EXPECT_FALSE(locate_periodic_box(0.0, {0.0, 0.0, 0.0}, {1.0, 1.0, 1.0}).enabled());
}

TEST(Periodic, ImagesForFacesEdgesAndCorners) {
  formats::ParticleBatch b;
  auto add = [&](double x, double y, double z) {
    b.x.push_back(x), b.y.push_back(y), b.z.push_back(z);
    b.h.push_back(0.05), b.mass.push_back(1.0), b.density.push_back(2.0);
    b.fields["u"].push_back(x);
  };
  add(0.5, 0.5, 0.5);     // inside: no image
  add(0.05, 0.5, 0.5);    // within 2h of x = 0: one image at x + L
  add(0.95, 0.05, 0.5);   // an edge: 3 images
  add(0.02, 0.03, 0.97);  // a corner: 7 images
  PeriodicBox box;
  box.size = 1.0;
  const formats::ParticleBatch* one = &b;
  const formats::ParticleBatch im = periodic_images({&one, 1}, box);
  ASSERT_EQ(im.size(), 1u + 3u + 7u);
  EXPECT_DOUBLE_EQ(im.x[0], 1.05);
  EXPECT_EQ(im.fields.at("u").size(), im.size());
  EXPECT_EQ(im.density.size(), im.size());
  // Every image lies within 2h outside a face (it reaches back into the box) and is the
  // original shifted by a lattice vector of the box.
  for (std::size_t i = 0; i < im.size(); ++i) {
    const glm::dvec3 p(im.x[i], im.y[i], im.z[i]);
    const glm::dvec3 wrapped = p - glm::floor(p);
    bool matches = false;
    for (std::size_t k = 1; k < b.size(); ++k)
      matches |= glm::length(wrapped - glm::dvec3(b.x[k], b.y[k], b.z[k])) < 1e-12;
    EXPECT_TRUE(matches) << i;
    ClipBox c;
    c.enabled = true;
    c.size = 1.0;
    EXPECT_FALSE(c.outside(p, 2.0 * im.h[i])) << i;
  }
  b.h[0] = 0.3;  // support 0.6 > L/2
  EXPECT_THROW(periodic_images({&one, 1}, box), std::invalid_argument);
}

TEST(Periodic, RayIntervalThroughTheBox) {
  Camera cam;
  cam.eye = {0.5, 0.5, 3.0};
  cam.look_at = {0.5, 0.5, 0.5};
  PeriodicBox box;
  box.size = 1.0;
  const ClipBox c = clip_box(box, ViewTransform(cam));
  double t0, t1;
  c.ray_interval({0, 0, 1}, t0, t1);  // straight through the centre: faces z = 1 and z = 0
  EXPECT_NEAR(t0, 2.0, 1e-12);
  EXPECT_NEAR(t1, 3.0, 1e-12);
  c.ray_interval(glm::normalize(glm::dvec3(1, 0, 1)), t0, t1);  // misses
  EXPECT_LE(t1, t0);
  // Through the side face x = 1: enters at z = 1 (t = 2√(1+a²)), leaves at x = 1.
  const double a = 0.2;
  c.ray_interval(glm::normalize(glm::dvec3(a, 0, 1)), t0, t1);
  EXPECT_NEAR(t0, 2.0 * std::sqrt(1 + a * a), 1e-12);
  EXPECT_NEAR(t1, 0.5 / a * std::sqrt(1 + a * a), 1e-12);
}

// 20³ particles on a lattice (spacing Δ, h = 1.3Δ, m = ρΔ³) in a periodic unit box, seen in
// perspective from outside. With the images, the SPH sum is the periodic lattice sum, uniform up
// to the lattice's partition-of-unity ripple e = max |Σ m W / ρ − 1| (computed here by brute
// force over one lattice cell, where the periodic field repeats); the column along a ray is
// ∫ Σ m W over its length ℓ inside the box, so |column/(ρ ℓ) − 1| <= e, plus the tables' and
// float32's ~1e-6. Without periodic images the rays near the faces lose up to half their
// column, and without clipping they gain the images' mass outside the box: both > 10%.
TEST(Periodic, UniformPeriodicMediumColumnIsDensityTimesPathLength) {
  const int n = 20;
  const double d = 1.0 / n, rho = 2.5;
  const formats::ParticleBatch b = lattice(n, rho);
  PeriodicBox box;
  box.size = 1.0;
  const formats::ParticleBatch* one = &b;
  const formats::ParticleBatch images = periodic_images({&one, 1}, box);
  const formats::ParticleBatch* both[2] = {&b, &images};

  Camera cam;
  cam.eye = {0.3, 0.65, 2.6};
  cam.look_at = {0.5, 0.5, 0.5};
  cam.fov_y_deg = 40;
  cam.width = cam.height = 64;
  const ViewTransform view(cam);
  const ClipBox clip = clip_box(box, view);
  RenderSettings s;
  s.mode = RenderMode::Column;
  s.min_h_cells = 0.0;
  auto render = [&](bool with_images, bool with_clip) {
    const ViewParticles p = make_view_particles(
        std::span<const formats::ParticleBatch* const>(both, with_images ? 2 : 1), view, s.field,
        "lattice", with_clip ? clip : ClipBox{});
    const DepthRange depth{0.1, 10.0, false};
    return ReferenceRenderer().render({view, p, depth, s}).image;
  };
  auto worst_error = [&](const Image& img) {
    double worst = 0.0;
    int rays = 0;
    for (int j = 0; j < cam.height; ++j)
      for (int i = 0; i < cam.width; ++i) {
        double t0, t1;
        clip.ray_interval(glm::normalize(view.pixel_ray(i, j)), t0, t1);
        if (t1 - t0 < 0.2) continue;  // grazing rays: ℓ shorter than a few h
        ++rays;
        worst = std::max(worst, std::abs(img.at(i, j) / (rho * (t1 - t0)) - 1.0));
      }
    EXPECT_GT(rays, 1500);
    return worst;
  };
  // The ripple: the field on a 9³ sampling of the cell [0.5, 0.5 + Δ]³ (interior, so only
  // originals contribute), against ρ.
  double ripple = 0.0;
  for (int a = 0; a <= 8; ++a)
    for (int c = 0; c <= 8; ++c)
      for (int e = 0; e <= 8; ++e) {
        const glm::dvec3 x = glm::dvec3(0.5) + d * glm::dvec3(a, c, e) / 8.0;
        double sum = 0.0;
        for (std::size_t i = 0; i < b.size(); ++i)
          sum += b.mass[i] * kernel_W(KernelType::CubicSplineM4,
                                      glm::length(x - glm::dvec3(b.x[i], b.y[i], b.z[i])), b.h[i]);
        ripple = std::max(ripple, std::abs(sum / rho - 1.0));
      }
  const double err = worst_error(render(true, true));
  std::printf("uniform periodic medium: worst column error %.3g, lattice ripple %.3g\n", err,
              ripple);
  EXPECT_LT(err, ripple + 1e-5);
  EXPECT_GT(worst_error(render(false, true)), 0.1);  // no images: the faces lose mass
  EXPECT_GT(worst_error(render(true, false)), 0.1);  // no clipping: images outside are seen
}

// --periodic tile: from inside the lattice box of the test above, the copies in view
// (visible_box_copies) fill space, so every ray sees ρ over its whole [near, far] segment, far
// beyond the box: column = ρ·(s_far − s_near), within the lattice ripple (4.4e-3 at h = 1.3Δ).
TEST(Periodic, TiledCopiesFillSpace) {
  const int n = 20;
  const double d = 1.0 / n, rho = 2.5;
  const formats::ParticleBatch b = lattice(n, rho);
  PeriodicBox box;
  box.size = 1.0;
  Camera cam;
  cam.eye = {0.31, 0.52, 0.47};
  cam.look_at = {1.0, 0.8, -0.6};
  cam.fov_y_deg = 50;
  cam.width = cam.height = 48;
  const ViewTransform view(cam);
  const double near = 0.2, far = 2.3;  // the segment spans more than two box sides
  // Copies up to the distance the corner rays reach at depth far (far·|d| at a corner pixel).
  const double reach_far = far * glm::length(view.pixel_ray(0, 0));
  const std::vector<glm::dvec3> copies = visible_box_copies(box, view, reach_far, 2.6 * d);
  EXPECT_GT(copies.size(), 8u);
  EXPECT_LT(copies.size(), 7u * 7u * 7u);  // only those in the frustum
  const std::vector<const formats::ParticleBatch*> parts(copies.size(), &b);
  RenderSettings s;
  s.min_h_cells = 0.0;
  const ViewParticles p = make_view_particles(parts, view, s.field, "lattice", {}, copies);
  const Image img = ReferenceRenderer().render({view, p, DepthRange{near, far, false}, s}).image;
  double worst = 0.0;
  for (int j = 0; j < cam.height; ++j)
    for (int i = 0; i < cam.width; ++i) {
      const double len = glm::length(view.pixel_ray(i, j));
      worst = std::max(worst, std::abs(img.at(i, j) / (rho * (far - near) * len) - 1.0));
    }
  std::printf("tiled periodic medium: worst column error %.3g over %zu copies\n", worst,
              copies.size());
  EXPECT_LT(worst, 4.4e-3);
}

}  // namespace
}  // namespace sphstream::runtime
