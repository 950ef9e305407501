// Interoperability with SPLASH (Price 2007), the established SPH plotting tool: SPLASH must read
// our GADGET-1 files with the intended smoothing-length convention (HSML = 2h; SPLASH halves
// it). A single particle's rendered column density is compared pixel by pixel with
// m f(R/h) / h^2, f the M4 kernel integrated along the line of sight (by quadrature here).
// Skipped where SPLASH is not installed (Debian package `splash`).
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "formats/snapshot_writer.h"
#include "runtime/core/kernel.h"

namespace sphstream::formats {
namespace {

namespace fs = std::filesystem;

// f(b) = ∫ w(sqrt(b^2 + t^2)) dt over the line, composite Simpson on each side of the kink of
// w at q = 1 (error ~1e-12 with 4000 intervals per piece).
double line_integral_m4(double b) {
  if (b >= 2.0) return 0.0;
  auto w = [&](double t) {
    return runtime::kernel_w(runtime::KernelType::CubicSplineM4, std::sqrt(b * b + t * t));
  };
  auto simpson = [&](double lo, double hi) {
    const int n = 4000;
    const double dt = (hi - lo) / n;
    double s = w(lo) + w(hi);
    for (int i = 1; i < n; ++i) s += (i % 2 ? 4.0 : 2.0) * w(lo + i * dt);
    return s * dt / 3.0;
  };
  const double tmax = std::sqrt(4.0 - b * b);
  if (b >= 1.0) return 2.0 * simpson(0.0, tmax);
  const double t1 = std::sqrt(1.0 - b * b);
  return 2.0 * (simpson(0.0, t1) + simpson(t1, tmax));
}

// The 2D float map of a PFM file ("Pf", width, height, scale < 0 for little endian). SPLASH
// writes it from Fortran, so the pixel block may sit inside a 4-byte record marker pair.
std::vector<float> read_pfm(const std::string& path, int& w, int& h) {
  std::ifstream in(path, std::ios::binary);
  std::string magic;
  double scale = 0;
  in >> magic >> w >> h >> scale;
  in.ignore(1 << 20, '\n');  // rest of the scale line
  const std::streampos data = in.tellg();
  in.seekg(0, std::ios::end);
  const std::size_t bytes = static_cast<std::size_t>(in.tellg() - data);
  std::vector<float> v(static_cast<std::size_t>(w) * h);
  in.seekg(data + std::streamoff(bytes == v.size() * 4 + 8 ? 4 : 0));
  in.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(v.size() * 4));
  EXPECT_EQ(magic, "Pf");
  EXPECT_LT(scale, 0.0);
  EXPECT_TRUE(in.good()) << path;
  return v;
}

TEST(SplashInterop, SingleParticleColumnDensityMatchesKernelIntegral) {
  if (!fs::exists("/usr/bin/splash")) GTEST_SKIP() << "splash is not installed";
  const fs::path dir =
      fs::temp_directory_path() / ("sphstream_splash_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  // One particle in the window [-1, 1]^2; two more far outside it (SPLASH wants a few).
  const double px = 0.2, py = -0.1, h = 0.3, m = 2.0;
  ParticleBatch b;
  b.x = {px, 8.0, -8.0};
  b.y = {py, 8.0, -8.0};
  b.z = {0.05, 8.0, -8.0};
  b.h = {h, 0.1, 0.1};
  b.mass = {m, 1.0, 1.0};
  b.density = {1.0, 1.0, 1.0};
  SnapshotWriteOptions o;
  o.format = SnapshotFormat::Gadget1;
  write_snapshot((dir / "one.gadget").string(), b, o);
  {
    std::ofstream limits(dir / "col.limits");  // x, y, z fixed to [-1, 1]; the rest free
    for (int c = 1; c <= 10; ++c) limits << (c <= 3 ? " -1.0 1.0\n" : " 0.0 0.0\n");
  }
  const int npix = 128;
  const std::string cmd = "cd '" + dir.string() + "' && splash -p col -f gadget -x 1 -y 2 " +
                          "-render 9 --npix=" + std::to_string(npix) +
                          " -dev /null -o pfm one.gadget < /dev/null > splash.log 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  int w = 0, hh = 0;
  const std::vector<float> img =
      read_pfm((dir / "one.gadget_columndensity_proj.pfm").string(), w, hh);
  ASSERT_EQ(w, npix);
  ASSERT_EQ(hh, npix);
  const double dx = 2.0 / npix, peak = m * line_integral_m4(0.0) / (h * h);
  double max_err = 0, total = 0;
  for (int j = 0; j < npix; ++j) {
    for (int i = 0; i < npix; ++i) {
      const double x = -1.0 + (i + 0.5) * dx, y = -1.0 + (j + 0.5) * dx;  // pixel centres
      const double ref = m * line_integral_m4(std::hypot(x - px, y - py) / h) / (h * h);
      max_err = std::max(max_err, std::abs(img[j * npix + i] - ref));
      total += img[j * npix + i] * dx * dx;
    }
  }
  std::printf(
      "SPLASH single particle: peak %.6g, max |splash - ref| %.3g (%.2e of peak), "
      "mass in image %.6f\n",
      peak, max_err, max_err / peak, total);
  // SPLASH's pixels are float32 and it evaluates its own tabulated kernel integral at the
  // pixel centres (measured: 6e-6 of the peak). 1e-4 of the peak leaves margin; a wrong
  // convention (h vs 2h) changes the peak 4-fold, a half-pixel shift by ~|dF/dR| dx/2 = 3%.
  EXPECT_LT(max_err, 1e-4 * peak);
  // The whole kernel lies inside the window: the image holds the particle's mass (the pixel sum
  // is a midpoint rule on a smooth integrand, error ~ dx^2; measured 3e-6).
  EXPECT_NEAR(total, m, 1e-4 * m);
  if (!HasFailure()) fs::remove_all(dir);
}

}  // namespace
}  // namespace sphstream::formats
