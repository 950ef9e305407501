// End-to-end tests of the sphstream program: bad input is refused with one line naming the file,
// the field and the first bad index, a non-zero exit and nothing at the output path; the real
// snapshots of tests/data render, and their column-density images integrate to the gas mass in
// view.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>

#include "formats/snapshot_reader.h"
#include "integration/cli_fixture.h"
#include "runtime/core/camera.h"
#include "runtime/core/image.h"

namespace sphstream::test {
namespace {

namespace fs = std::filesystem;

const std::string kData = SPHSTREAM_SHARED_DATA;

int count_lines(const std::string& s) { return int(std::count(s.begin(), s.end(), '\n')); }

// The refusal contract: non-zero exit, exactly one line on stderr naming `file` and each of
// `needles`, and nothing but the input left in the directory (no image, no temporary).
void expect_refused(const TempDir& dir, const std::string& file,
                    const std::vector<std::string>& needles) {
  const std::string out = dir.file("out.png"), raw = dir.file("out.npy");
  const CommandResult r = run_sphstream("render '" + file + "' -o '" + out + "' --raw '" + raw +
                                        "' --width 32 --height 32");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find(file), std::string::npos) << r.err;
  for (const auto& n : needles) EXPECT_NE(r.err.find(n), std::string::npos) << n << " in " << r.err;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(raw));
  const auto entries = dir.entries();
  EXPECT_EQ(entries.size(), 1u) << "left behind: " << entries.size() << " entries";
}

TEST(CliBadInput, MissingDataset) {
  TempDir dir;
  const std::string file = dir.file("no_hsml.hdf5");
  auto d = small_scene(64);
  d.erase("SmoothingLength");
  write_gadget_hdf5(file, 64, d);
  expect_refused(dir, file, {"SmoothingLength"});
}

TEST(CliBadInput, NanPosition) {
  TempDir dir;
  const std::string file = dir.file("nan.hdf5");
  auto d = small_scene(64);
  d["Coordinates"][3 * 17 + 1] = std::numeric_limits<double>::quiet_NaN();
  write_gadget_hdf5(file, 64, d);
  expect_refused(dir, file, {"Coordinates", "[17]"});
}

TEST(CliBadInput, InfPosition) {
  TempDir dir;
  const std::string file = dir.file("inf.hdf5");
  auto d = small_scene(64);
  d["Coordinates"][3 * 40 + 2] = -std::numeric_limits<double>::infinity();
  write_gadget_hdf5(file, 64, d);
  expect_refused(dir, file, {"Coordinates", "[40]"});
}

TEST(CliBadInput, NonPositiveSmoothingLength) {
  TempDir dir;
  const std::string file = dir.file("h.hdf5");
  auto d = small_scene(64);
  d["SmoothingLength"][5] = 0.0;
  d["SmoothingLength"][9] = -1.0;
  write_gadget_hdf5(file, 64, d);
  expect_refused(dir, file, {"SmoothingLength", "[5]"});
}

TEST(CliBadInput, NonPositiveMass) {
  TempDir dir;
  const std::string file = dir.file("m.hdf5");
  auto d = small_scene(64);
  d["Masses"][3] = -2.0;
  write_gadget_hdf5(file, 64, d);
  expect_refused(dir, file, {"Masses", "[3]"});
}

TEST(CliBadInput, TruncatedFile) {
  TempDir dir;
  const std::string file = dir.file("truncated.gadget");
  fs::copy_file(kData + "/phantom-sedov-t0.1.gadget", file);
  fs::resize_file(file, 2'000'000);  // inside the VEL/ID blocks of the 3.77 MB file
  expect_refused(dir, file, {});
}

TEST(CliBadInput, NotASnapshot) {
  TempDir dir;
  const std::string file = dir.file("junk.bin");
  { std::ofstream(file) << "this is not a snapshot\n"; }
  expect_refused(dir, file, {});
}

TEST(Cli, HelpDescribesEveryOption) {
  const CommandResult r = run_sphstream("render --help");
  EXPECT_EQ(r.exit_code, 0);
  for (const char* opt :
       {"--raw", "--stats", "--mode", "--width", "--height", "--eye", "--look-at", "--up", "--fov",
        "--near", "--far", "--field", "--tf", "--iso", "--kernel", "--normalize", "--backend"})
    EXPECT_NE(r.out.find(opt), std::string::npos) << opt;
  EXPECT_EQ(run_sphstream("--help").exit_code, 0);
}

// Image-plane integral of a column-density image, ∫ Σ du dv over the tangent-plane coordinates
// (u, v) = (x/z, y/z), against its value for the particles: a particle of mass m at distance r
// subtends ∫ Σ dΩ = m/r² (to O((h/r)²)), and dΩ = du dv (1+u²+v²)^{-3/2}, so
//     ∫ Σ du dv = Σ_j m_j √(1 + u_j² + v_j²) / z_j².
// This is "the gas mass in view" for a perspective camera, exact to first order.
struct MassCheck {
  double image_integral = 0.0, expected = 0.0;
};

MassCheck check_mass(const std::string& snapshot, const runtime::Camera& cam,
                     const std::string& npy) {
  const runtime::Image img = runtime::read_npy(npy);
  const runtime::ViewTransform view(cam);
  const double du = 2.0 * view.tan_half_fov_y() * view.aspect() / cam.width;
  const double dv = 2.0 * view.tan_half_fov_y() / cam.height;
  MassCheck m;
  for (float v : img.pixels) m.image_integral += double(v) * du * dv;
  const formats::ParticleBatch b = formats::read_snapshot({snapshot});
  for (std::size_t i = 0; i < b.size(); ++i) {
    const glm::dvec3 p = view.to_view({b.x[i], b.y[i], b.z[i]});
    const double u = p.x / p.z, w = p.y / p.z;
    m.expected += b.mass[i] * std::sqrt(1.0 + u * u + w * w) / (p.z * p.z);
  }
  return m;
}

struct RealSnapshot {
  const char* file;
  glm::dvec3 eye, look_at;
};

class RealSnapshotColumn : public ::testing::TestWithParam<std::tuple<RealSnapshot, const char*>> {
};

TEST_P(RealSnapshotColumn, IntegratesToTheMassInView) {
  const auto& [snap, backend] = GetParam();
  TempDir dir;
  runtime::Camera cam;
  cam.eye = snap.eye;
  cam.look_at = snap.look_at;
  cam.fov_y_deg = 30.0;
  cam.width = cam.height = 192;
  const std::string file = kData + "/" + snap.file, npy = dir.file("col.npy");
  char args[1024];
  std::snprintf(args, sizeof args,
                "render '%s' --mode column --width %d --height %d --eye %.17g,%.17g,%.17g "
                "--look-at %.17g,%.17g,%.17g --fov 30 --backend %s --raw '%s' -o '%s' --stats '%s'",
                file.c_str(), cam.width, cam.height, cam.eye.x, cam.eye.y, cam.eye.z, cam.look_at.x,
                cam.look_at.y, cam.look_at.z, backend, npy.c_str(), dir.file("col.png").c_str(),
                dir.file("stats.json").c_str());
  const CommandResult r = run_sphstream(args);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir.file("col.png")));
  EXPECT_TRUE(fs::exists(dir.file("stats.json")));
  const MassCheck m = check_mass(file, cam, npy);
  // Error budget: the O((h/r)²) term of the solid-angle approximation (h/r <= 0.03 here: <= 1e-3),
  // and the midpoint rule over pixel centres of footprints at least 2 pixels in radius
  // (widening, min_h_cells = 1). Measured: 0.8e-4 to 1.6e-4 for both backends on all three
  // snapshots; 1e-3 leaves room for the GL renderer's float accumulation and 2D level of detail
  // (stated bound 1e-3 rel. L2, but sum-preserving to ~1e-5) while a lost cluster or a wrong h
  // convention (a factor 2 in h moves mass between pixels and off the image edge) still fails.
  std::printf("%s via %s: image integral / mass in view = %.6f\n", snap.file, backend,
              m.image_integral / m.expected);
  EXPECT_NEAR(m.image_integral / m.expected, 1.0, 1e-3);
}

std::string file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// A column-density image is coloured by --tf over --range (both had been ignored in column mode:
// every PNG was viridis over four decades below its own maximum, so a fly-through's frames had
// no common scale). The PNG is exactly runtime::write_png of the raw image with that range and
// colormap, differs from the automatic one, and a bad --tf is refused before the input is read.
TEST(Cli, ColumnImageTakesTheRangeAndColoursAsked) {
  TempDir dir;
  const std::string file = kData + "/gadget2-lcdm-gas-z0.hdf5";
  const std::string cam = "render '" + file +
                          "' --width 48 --height 40 --eye 25000,25000,120000 --look-at "
                          "25000,25000,25000 --fov 30 --backend cpu ";
  ASSERT_EQ(
      run_sphstream(cam + "--raw '" + dir.file("c.npy") + "' -o '" + dir.file("auto.png") + "'")
          .exit_code,
      0);
  const CommandResult r =
      run_sphstream(cam + "--range 1e-9,3e-7 --tf magma -o '" + dir.file("asked.png") + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const runtime::Image image = runtime::read_npy(dir.file("c.npy"));
  runtime::write_png(dir.file("want-auto.png"), image);
  runtime::write_png(dir.file("want-asked.png"), image, 1e-9, 3e-7, "magma");
  EXPECT_EQ(file_bytes(dir.file("auto.png")), file_bytes(dir.file("want-auto.png")));
  EXPECT_EQ(file_bytes(dir.file("asked.png")), file_bytes(dir.file("want-asked.png")));
  EXPECT_NE(file_bytes(dir.file("asked.png")), file_bytes(dir.file("auto.png")));
  // The asked range is not vacuous here: the image spans more than it.
  const auto [lo, hi] = runtime::column_colour_range(image);
  EXPECT_TRUE(lo < 1e-9 || hi > 3e-7) << lo << " " << hi;

  const CommandResult bad =
      run_sphstream(cam + "--tf no-such-map -o '" + dir.file("bad.png") + "'");
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.err.find("no-such-map"), std::string::npos) << bad.err;
  EXPECT_EQ(count_lines(bad.err), 1) << bad.err;
  EXPECT_FALSE(fs::exists(dir.file("bad.png")));
}

// The default DVR of the GADGET box (log density, default camera) takes its absorption from the
// particles (opacity_length.h) instead of 4/(far − near): the box (the pixels it covers, alpha >
// 0.01) is mostly opaque and lit. Measured at 64²: the box covers 26% of the image, mean opacity
// there 0.77, mean luminance 0.18 (under the old rule, absorption 12.5 times smaller: 0.18 and
// 0.048).
TEST(Cli, DefaultDvrOfTheBoxShowsTheGas) {
  TempDir dir;
  const std::string npy = dir.file("dvr.npy");
  const CommandResult r =
      run_sphstream("render '" + kData + "/gadget2-lcdm-gas-z0.hdf5' --mode dvr --log --width 64 " +
                    "--height 64 --raw '" + npy + "' -o '" + dir.file("dvr.png") + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const runtime::Image img = runtime::read_npy(npy);
  ASSERT_EQ(img.channels, 4);
  int covered = 0;
  double alpha = 0.0, luma = 0.0;
  for (int j = 0; j < img.height; ++j)
    for (int i = 0; i < img.width; ++i) {
      if (!(img.at(i, j, 3) > 0.01f)) continue;
      ++covered;
      alpha += img.at(i, j, 3);
      luma += 0.2126 * img.at(i, j, 0) + 0.7152 * img.at(i, j, 1) + 0.0722 * img.at(i, j, 2);
    }
  ASSERT_GT(covered, img.width * img.height / 10);
  std::printf("box dvr: covers %d pixels, mean opacity %.3f, mean luminance %.3f\n", covered,
              alpha / covered, luma / covered);
  EXPECT_GT(alpha / covered, 0.5);
  EXPECT_GT(luma / covered, 0.1);
}

// --backend auto (the default) takes the cpu renderer for the column mode where EGL offers only
// a software rasteriser (as here: Mesa llvmpipe) and GL on a GPU, and GL for the volume modes;
// the stats say which and why. --backend cpu refuses the volume modes, naming the option.
TEST(Cli, AutoBackendSaysWhichAndWhy) {
  TempDir dir;
  const std::string file = kData + "/phantom-sedov-t0.1.gadget";
  for (const char* mode : {"column", "dvr"}) {
    const std::string stats = dir.file(std::string(mode) + ".json");
    const CommandResult r =
        run_sphstream("render '" + file + "' --mode " + mode + " --width 48 --height 48 --stats '" +
                      stats + "' -o '" + dir.file(std::string(mode) + ".png") + "'");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    std::ifstream in(stats);
    const nlohmann::json j = nlohmann::json::parse(in);
    const std::string backend = j["backend"], reason = j["backend_reason"], device = j["device"];
    std::printf("%s: %s (%s)\n", mode, backend.c_str(), reason.c_str());
    // Both modes: cpu where EGL offers only a software rasteriser, else GL on the GPU.
    const bool software = reason.find("software rasteriser") != std::string::npos;
    EXPECT_EQ(backend, software ? "cpu" : "gl") << reason;
    EXPECT_TRUE(software || reason.find("GPU") != std::string::npos) << reason;
    EXPECT_NE(r.out.find("via " + backend), std::string::npos) << r.out;
  }
  // The full grid is GL's and the reference's only.
  const CommandResult refused =
      run_sphstream("render '" + file + "' --mode iso --iso 1 --grid full --backend cpu -o '" +
                    dir.file("iso.png") + "'");
  EXPECT_NE(refused.exit_code, 0);
  EXPECT_NE(refused.err.find("--backend cpu"), std::string::npos) << refused.err;
  EXPECT_FALSE(fs::exists(dir.file("iso.png")));
}

INSTANTIATE_TEST_SUITE_P(
    Data, RealSnapshotColumn,
    ::testing::Combine(
        ::testing::Values(
            RealSnapshot{"gadget2-lcdm-gas-z0.hdf5", {25000, 25000, 175000}, {25000, 25000, 25000}},
            RealSnapshot{"gadget2-lcdm-gas-z2.hdf5", {25000, 25000, 175000}, {25000, 25000, 25000}},
            RealSnapshot{"phantom-sedov-t0.1.gadget", {0.3, 0.2, 3.0}, {0, 0, 0}}),
        ::testing::Values("gl", "cpu", "reference")),
    [](const auto& info) {
      std::string name = std::string(std::get<0>(info.param).file) + "_" + std::get<1>(info.param);
      for (char& c : name)
        if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
      return name;
    });

}  // namespace
}  // namespace sphstream::test
