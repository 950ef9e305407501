// plummer_error: relative L2 error of a column-density image of the benchmark's Plummer sphere
// (M = 1, a = 1, centred at the origin, sampled to r_t = 50a) against the analytic column density.
//   plummer_error --npy IMG.npy --fov DEG --distance D     sphstream's perspective camera on +z
//   plummer_error --pfm IMG.pfm --half-width X             SPLASH's orthographic x-y projection
// --npy may be given several times (images of one size, e.g. bench/run.sh's settings of a scene):
// the analytic image, 400 density samples per perspective ray, is then computed once, and each
// file gets a line "rel_l2_vs_analytic E FILE".
// Perspective rays start at the camera, so their analytic value is the full line's minus the part
// behind the camera (Simpson quadrature); orthographic ones see M a²/(π(a²+R²)²).
// Both are scaled by 1/f_t for the truncation. Used by bench/column_vs_splash.sh, so that
// sphstream and SPLASH are held against the same exact answer.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "generate/plummer.h"
#include "runtime/core/camera.h"
#include "runtime/core/image.h"

namespace {

using sphstream::gen::plummer_density;

// Column density along a ray that starts at `origin` and runs to infinity in direction `dir`
// (unit): the full line's analytic M a²/(π(a²+b²)²), b the impact parameter, minus the part
// behind the origin, ∫_{-∞}^{0} ρ ds, by composite Simpson over [−60, 0] (the density there is
// ≤ ρ(|origin|) and smooth on scale a; its share of the total is ~1e-4, so 400 intervals are
// ample).
double ray_column(const glm::dvec3& origin, const glm::dvec3& dir) {
  const double s0 = -glm::dot(origin, dir);  // closest approach to the centre
  const double b2 = glm::dot(origin + s0 * dir, origin + s0 * dir);
  const double full = 1.0 / (M_PI * (1.0 + b2) * (1.0 + b2));
  const int n = 400;
  const double ds = 60.0 / n;
  double behind = 0.0;
  for (int k = 0; k <= n; ++k) {
    const double w = (k == 0 || k == n) ? 1.0 : (k % 2 ? 4.0 : 2.0);
    behind += w * plummer_density(1.0, 1.0, glm::length(origin - (k * ds) * dir));
  }
  return full - behind * ds / 3.0;
}

sphstream::runtime::Image read_pfm(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string magic;
  int w = 0, h = 0;
  double scale = 0.0;
  in >> magic >> w >> h >> scale;
  in.ignore(1 << 20, '\n');  // SPLASH pads the scale line with spaces
  if (magic != "Pf" || w <= 0 || h <= 0) throw std::runtime_error(path + ": not a grey PFM");
  sphstream::runtime::Image img(w, h, 1);
  std::vector<float> rows(std::size_t(w) * h);
  in.read(reinterpret_cast<char*>(rows.data()), std::streamsize(rows.size() * 4));
  if (!in) throw std::runtime_error(path + ": truncated");
  // PFM stores rows bottom to top; Image has row 0 at the top.
  for (int r = 0; r < h; ++r)
    std::memcpy(&img.pixels[std::size_t(r) * w], &rows[std::size_t(h - 1 - r) * w], 4 * w);
  return img;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> npys;
  std::string pfm;
  double fov = 40.0, distance = 6.0, half_width = 0.0;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--npy")
      npys.push_back(argv[i + 1]);
    else if (a == "--pfm")
      pfm = argv[i + 1];
    else if (a == "--fov")
      fov = std::stod(argv[i + 1]);
    else if (a == "--distance")
      distance = std::stod(argv[i + 1]);
    else if (a == "--half-width")
      half_width = std::stod(argv[i + 1]);
  }
  if (npys.empty() == pfm.empty()) {
    std::fprintf(stderr,
                 "usage: plummer_error --npy F [--npy F2 ...] [--fov D --distance D] | --pfm F "
                 "--half-width X\n");
    return 2;
  }
  const double ft = sphstream::gen::plummer_truncated_fraction(50.0);
  std::vector<sphstream::runtime::Image> images;
  if (pfm.empty())
    for (const std::string& f : npys) images.push_back(sphstream::runtime::read_npy(f));
  else
    images.push_back(read_pfm(pfm));
  const int width = images[0].width, height = images[0].height;
  for (std::size_t k = 1; k < images.size(); ++k)
    if (images[k].width != width || images[k].height != height || images[k].channels != 1)
      throw std::runtime_error(npys[k] + ": not the first image's size");
  std::vector<double> exact(std::size_t(width) * height);
  if (pfm.empty()) {
    sphstream::runtime::Camera cam;
    cam.eye = {0, 0, distance};
    cam.look_at = {0, 0, 0};
    cam.fov_y_deg = fov;
    cam.width = width;
    cam.height = height;
    const sphstream::runtime::ViewTransform view(cam);
    // Rows split over the cores: the quadrature is ~10 s of one core at 1024².
    const int threads = int(std::max(1u, std::thread::hardware_concurrency()));
    std::vector<std::thread> pool;
    for (int t = 0; t < threads; ++t)
      pool.emplace_back([&, t] {
        for (int j = t; j < height; j += threads)
          for (int i = 0; i < width; ++i) {
            const glm::dvec3 d = view.pixel_ray(i, j);
            const glm::dvec3 world =
                glm::normalize(d.x * view.right() + d.y * view.up() + d.z * view.forward());
            exact[std::size_t(j) * width + i] = ray_column(cam.eye, world) / ft;
          }
      });
    for (std::thread& t : pool) t.join();
  } else {
    for (int j = 0; j < height; ++j)
      for (int i = 0; i < width; ++i) {
        const double x = -half_width + (i + 0.5) * 2.0 * half_width / width;
        const double y = half_width - (j + 0.5) * 2.0 * half_width / height;
        const double R2 = x * x + y * y;
        exact[std::size_t(j) * width + i] = 1.0 / (M_PI * (1.0 + R2) * (1.0 + R2)) / ft;
      }
  }
  for (std::size_t k = 0; k < images.size(); ++k) {
    double d2 = 0.0, r2 = 0.0;
    for (std::size_t p = 0; p < exact.size(); ++p) {
      const double d = images[k].pixels[p] - exact[p];
      d2 += d * d;
      r2 += exact[p] * exact[p];
    }
    if (images.size() == 1)
      std::printf("rel_l2_vs_analytic %.6g\n", std::sqrt(d2 / r2));
    else
      std::printf("rel_l2_vs_analytic %.6g %s\n", std::sqrt(d2 / r2), npys[k].c_str());
  }
  return 0;
}
