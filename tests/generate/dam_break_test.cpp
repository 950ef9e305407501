// The dam-break column: lattice counts and spacing, mass and h conventions, the SPH density
// (rho0 inside, lower at the surface), the signed hydrostatic pressure, and a round trip of
// Pressure through the GADGET HDF5 writer and reader.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>

#include "formats/snapshot_reader.h"
#include "formats/snapshot_writer.h"
#include "generate/dam_break.h"

namespace sphstream::gen {
namespace {

namespace fs = std::filesystem;

// Lattice indices of particle q (x fastest, then z, then y).
std::array<std::int64_t, 3> cell(const DamBreakScene& s, std::size_t q) {
  const auto [nx, ny, nz] = s.lattice;
  const auto i = static_cast<std::int64_t>(q);
  return {i % nx, i / (nx * nz), (i / nx) % nz};
}

// Steps from particle q to the nearest face of the lattice.
std::int64_t depth_inside(const DamBreakScene& s, std::size_t q) {
  const auto c = cell(s, q);
  std::int64_t d = std::numeric_limits<std::int64_t>::max();
  for (int a = 0; a < 3; ++a) d = std::min({d, c[a], s.lattice[a] - 1 - c[a]});
  return d;
}

TEST(DamBreak, DefaultLatticeIsClosestToN) {
  const DamBreakOptions o;  // n = 25000, 1 : 2 : 0.5 (x : y : z)
  const DamBreakScene s = make_dam_break(o);
  EXPECT_EQ(s.lattice, (std::array<std::int64_t, 3>{29, 58, 15}));
  EXPECT_EQ(s.batch.size(), 29u * 58u * 15u);  // 25230
  // The neighbouring lattices (28: 28x56x14 = 21952, 30: 30x60x15 = 27000) are farther.
  EXPECT_EQ(s.dx, 1.0 / 29);
  EXPECT_EQ(dam_break_lattice(o), s.lattice);
  std::printf("dambreak default: %lld x %lld x %lld = %zu particles, dx %.6g, h %.6g, m %.6g\n",
              static_cast<long long>(s.lattice[0]), static_cast<long long>(s.lattice[1]),
              static_cast<long long>(s.lattice[2]), s.batch.size(), s.dx, s.h, s.mass);
}

TEST(DamBreak, CountTracksNAndAspect) {
  for (std::uint64_t n : {1ull, 100ull, 5000ull, 200000ull}) {
    DamBreakOptions o;
    o.n = n;
    const auto l = dam_break_lattice(o);
    const double count = static_cast<double>(l[0] * l[1] * l[2]);
    if (n >= 5000) {
      EXPECT_NEAR(count / static_cast<double>(n), 1.0, 0.15) << n;
    }
    EXPECT_GE(l[2], 1);
    EXPECT_EQ(l[1], std::max<std::int64_t>(1, std::llround(2.0 * static_cast<double>(l[0]))));
  }
}

TEST(DamBreak, ExactLatticeSpacingAndExtent) {
  DamBreakOptions o;
  o.n = 4000;
  o.jitter = 0.0;
  const DamBreakScene s = make_dam_break(o);
  const auto& b = s.batch;
  for (std::size_t q = 0; q < b.size(); ++q) {
    const auto c = cell(s, q);
    ASSERT_EQ(b.x[q], (static_cast<double>(c[0]) + 0.5) * s.dx) << q;
    ASSERT_EQ(b.y[q], (static_cast<double>(c[1]) + 0.5) * s.dx) << q;
    ASSERT_EQ(b.z[q], (static_cast<double>(c[2]) + 0.5) * s.dx) << q;
  }
  // Neighbours along x are dx apart; the filled box is within dx/2 of the requested one.
  EXPECT_NEAR(b.x[1] - b.x[0], s.dx, 1e-15);
  EXPECT_DOUBLE_EQ(s.width, o.width);
  EXPECT_LE(std::abs(s.height - o.height), 0.5 * s.dx);
  EXPECT_LE(std::abs(s.depth - o.depth), 0.5 * s.dx);
}

TEST(DamBreak, JitterIsSmallAndSeeded) {
  const DamBreakScene a = make_dam_break({});
  const DamBreakScene lattice = [] {
    DamBreakOptions o;
    o.jitter = 0.0;
    return make_dam_break(o);
  }();
  double most = 0.0;
  for (std::size_t q = 0; q < a.batch.size(); ++q)
    most = std::max({most, std::abs(a.batch.x[q] - lattice.batch.x[q]),
                     std::abs(a.batch.y[q] - lattice.batch.y[q]),
                     std::abs(a.batch.z[q] - lattice.batch.z[q])});
  EXPECT_GT(most, 0.0);
  EXPECT_LE(most, 1e-3 * a.dx * (1 + 1e-9));
  EXPECT_EQ(make_dam_break({}).batch.x, a.batch.x);  // same seed, same particles
  DamBreakOptions other;
  other.seed = 2;
  EXPECT_NE(make_dam_break(other).batch.x, a.batch.x);
}

TEST(DamBreak, MassAndSmoothingLength) {
  const DamBreakOptions o;
  const DamBreakScene s = make_dam_break(o);
  const auto& b = s.batch;
  EXPECT_DOUBLE_EQ(s.mass, 1000.0 * s.dx * s.dx * s.dx);
  EXPECT_DOUBLE_EQ(s.h, 1.3 * s.dx);
  double total = 0.0;
  for (std::size_t q = 0; q < b.size(); ++q) {
    ASSERT_EQ(b.mass[q], s.mass);
    ASSERT_EQ(b.h[q], s.h);
    total += b.mass[q];
  }
  // rho0 times the filled volume, which is the requested W D H up to the lattice rounding.
  const double filled = s.width * s.height * s.depth;
  EXPECT_NEAR(total / (o.rho0 * filled), 1.0, 1e-12);
  const double requested = o.width * o.height * o.depth;
  const double rounding = 0.5 * s.dx * (1 / o.height + 1 / o.depth);  // relative, first order
  EXPECT_LE(std::abs(filled / requested - 1.0), rounding * 1.01);
}

TEST(DamBreak, DensityIsRho0InsideAndLowerAtTheSurface) {
  for (auto kernel : {runtime::KernelType::CubicSplineM4, runtime::KernelType::WendlandC2}) {
    DamBreakOptions o;
    o.kernel = kernel;
    const DamBreakScene s = make_dam_break(o);
    const auto& b = s.batch;
    ASSERT_TRUE(b.has_density());
    double inside_lo = std::numeric_limits<double>::infinity(), inside_hi = 0, face_hi = 0,
           corner_hi = 0;
    for (std::size_t q = 0; q < b.size(); ++q) {
      const std::int64_t d = depth_inside(s, q);
      if (d >= 2) {  // the support (2.6 dx) lies wholly inside
        inside_lo = std::min(inside_lo, b.density[q]);
        inside_hi = std::max(inside_hi, b.density[q]);
      } else if (d == 0) {
        face_hi = std::max(face_hi, b.density[q]);
      }
    }
    corner_hi = b.density[0];  // (0, 0, 0)
    // M4 sums to 0.9973 on the lattice at h = 1.3 dx; Wendland C2 to 1.0095, the jitter adding
    // up to 0.1%: within 1% only for M4 (the default).
    const double tol = kernel == runtime::KernelType::CubicSplineM4 ? 0.01 : 0.015;
    EXPECT_NEAR(inside_lo / o.rho0, 1.0, tol) << runtime::kernel_name(kernel);
    EXPECT_NEAR(inside_hi / o.rho0, 1.0, tol) << runtime::kernel_name(kernel);
    EXPECT_LT(face_hi, 0.85 * o.rho0);  // a face has about 0.77 rho0, edges and corners less
    EXPECT_LT(corner_hi, 0.5 * o.rho0);
    EXPECT_GT(corner_hi, 0.4 * o.rho0);
  }
  // The lattice sum of M4 at h = 1.3 dx (closed-form sum over the 5^3 stencil: 0.99726).
  DamBreakOptions exact;
  exact.jitter = 0.0;
  const DamBreakScene s = make_dam_break(exact);
  const std::size_t mid = (static_cast<std::size_t>(29 * 15) * 29) + 7 * 29 + 14;
  ASSERT_GE(depth_inside(s, mid), 2);
  EXPECT_NEAR(s.batch.density[mid] / 1000.0, 0.99726, 1e-5);
}

TEST(DamBreak, PressureIsHydrostaticAndSigned) {
  const DamBreakOptions o;
  const DamBreakScene s = make_dam_break(o);
  const auto& b = s.batch;
  ASSERT_EQ(b.fields.count("Pressure"), 1u);
  const auto& p = b.fields.at("Pressure");
  ASSERT_EQ(p.size(), b.size());
  const double bottom = o.rho0 * o.gravity * s.height;
  EXPECT_DOUBLE_EQ(s.p_offset, 0.5 * bottom);
  for (std::size_t q = 0; q < b.size(); ++q)
    ASSERT_NEAR(p[q], o.rho0 * o.gravity * (s.height - b.y[q]) - 0.5 * bottom, 1e-9 * bottom) << q;
  // Bottom layer at y = dx/2, top layer at H - dx/2: +-(bottom/2 - rho0 g dx/2), up to jitter.
  const auto [lo, hi] = std::minmax_element(p.begin(), p.end());
  const double edge = 0.5 * bottom - 0.5 * o.rho0 * o.gravity * s.dx;
  const double slack = o.rho0 * o.gravity * 1e-3 * s.dx * 1.001;
  EXPECT_NEAR(*hi, edge, slack);
  EXPECT_NEAR(*lo, -edge, slack);
  EXPECT_GT(p.front(), 0.0);  // the floor
  EXPECT_LT(p.back(), 0.0);   // the free surface
}

TEST(DamBreak, PressureSurvivesTheHdf5RoundTrip) {
  const fs::path dir =
      fs::temp_directory_path() / ("sphstream_dambreak_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  DamBreakOptions o;
  o.n = 3000;
  const DamBreakScene s = make_dam_break(o);
  const auto paths = formats::write_snapshot((dir / "water.hdf5").string(), s.batch, {});
  formats::ReadOptions ro;
  ro.fields = {"Pressure"};
  formats::SnapshotInfo info;
  const formats::ParticleBatch b = formats::read_snapshot(paths, ro, &info);
  fs::remove_all(dir);
  ASSERT_EQ(b.size(), s.batch.size());
  EXPECT_NE(std::find(info.available_fields.begin(), info.available_fields.end(), "Pressure"),
            info.available_fields.end());
  ASSERT_NE(b.column("Pressure"), nullptr);
  const auto& p = *b.column("Pressure");
  auto f32 = [](double v) { return double(static_cast<float>(v)); };
  for (std::size_t q = 0; q < b.size(); ++q) {
    ASSERT_EQ(b.x[q], s.batch.x[q]) << q;  // Coordinates are float64
    ASSERT_EQ(b.y[q], s.batch.y[q]) << q;
    ASSERT_EQ(b.h[q], 0.5 * f32(2.0 * s.h)) << q;  // the file holds the support 2h
    ASSERT_EQ(b.mass[q], f32(s.mass)) << q;
    ASSERT_EQ(b.density[q], f32(s.batch.density[q])) << q;
    ASSERT_EQ(p[q], f32(s.batch.fields.at("Pressure")[q])) << q;
  }
  EXPECT_LT(*std::min_element(p.begin(), p.end()), 0.0);
  EXPECT_GT(*std::max_element(p.begin(), p.end()), 0.0);
}

}  // namespace
}  // namespace sphstream::gen
