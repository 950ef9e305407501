// `sphstream fly`: every frame of a path equals `render` with that frame's camera (the pager
// serves the exact cut), nodes stay cached between frames (and are read again without a
// cache), a frame-time target chooses the level of detail (and a still camera refines to the
// exact cut), --range colours every frame alike, and a bad frame pattern or path file is refused
// with the option or key named.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>

#include <nlohmann/json.hpp>

#include "integration/cli_fixture.h"
#include "runtime/core/image.h"

namespace sphstream::test {
namespace {

class Fly : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir;
    const std::string snap = dir_->file("p.hdf5");
    ASSERT_EQ(run_sphstream("generate plummer --n 20000 --truncate 5 -o '" + snap + "'").exit_code,
              0);
    ASSERT_EQ(run_sphstream("preprocess '" + snap + "' -o '" + dir_->file("p.store") +
                            "' --leaf-capacity 512")
                  .exit_code,
              0);
    std::ofstream(dir_->file("path.json")) << R"({"keyframes": [
        {"time": 0, "eye": [0, 0, 12], "look_at": [0, 0, 0], "fov": 50},
        {"time": 1, "eye": [6, 3, 9]},
        {"time": 3, "eye": [10, -2, 2], "look_at": [0.5, 0, 0], "fov": 40}]})";
    std::ofstream(dir_->file("still.json")) << R"({"keyframes": [
        {"time": 0, "eye": [0, 0, 12], "fov": 50}, {"time": 1, "eye": [0, 0, 12]}]})";
  }
  static void TearDownTestSuite() { delete dir_; }

  static nlohmann::json fly(const std::string& args) {
    const std::string js = dir_->file("fly.json");
    const auto r = run_sphstream("fly '" + dir_->file("p.store") + "' --width 96 --height 96 " +
                                 args + " --stats '" + js + "'");
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return nlohmann::json::parse(std::ifstream(js));
  }
  // Relative L2 distance of frame k of two --raw patterns (of one %d each).
  static double raw_difference(const char* a, const char* b, int k) {
    char fa[32], fb[32];
    std::snprintf(fa, sizeof fa, a, k);
    std::snprintf(fb, sizeof fb, b, k);
    return runtime::relative_l2(runtime::read_npy(dir_->file(fa)),
                                runtime::read_npy(dir_->file(fb)));
  }
  static std::string vec(const nlohmann::json& v) {
    char buf[128];
    std::snprintf(buf, sizeof buf, "%.17g,%.17g,%.17g", v[0].get<double>(), v[1].get<double>(),
                  v[2].get<double>());
    return buf;
  }
  static TempDir* dir_;
};
TempDir* Fly::dir_ = nullptr;

TEST_F(Fly, EveryFrameEqualsRenderOfItsCamera) {
  const nlohmann::json s = fly("--path '" + dir_->file("path.json") + "' --frames 4 --raw '" +
                               dir_->file("f%02d.npy") + "' --quality 2");
  ASSERT_EQ(s["frames"].size(), 4u);
  for (int k = 0; k < 4; ++k) {
    const nlohmann::json& cam = s["frames"][k]["camera"];
    const std::string npy = dir_->file("r.npy");
    char fov[64];
    std::snprintf(fov, sizeof fov, "%.17g", cam["fov_y_deg"].get<double>());
    const auto r = run_sphstream("render '" + dir_->file("p.store") +
                                 "' --width 96 --height 96 --quality 2 --eye " + vec(cam["eye"]) +
                                 " --look-at " + vec(cam["look_at"]) + " --up " + vec(cam["up"]) +
                                 " --fov " + fov + " --raw '" + npy + "'");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    char name[32];
    std::snprintf(name, sizeof name, "f%02d.npy", k);
    const runtime::Image frame = runtime::read_npy(dir_->file(name));
    // The same cut, the same particles in the same order through the same GL path.
    EXPECT_LT(runtime::relative_l2(frame, runtime::read_npy(npy)), 1e-6) << "frame " << k;
  }
  // The path's keyframes: frame 0 is the first, the last frame the last (both ends included).
  EXPECT_EQ(vec(s["frames"][0]["camera"]["eye"]), vec(nlohmann::json{0, 0, 12}));
  EXPECT_EQ(vec(s["frames"][3]["camera"]["eye"]), vec(nlohmann::json{10, -2, 2}));
}

// --range gives every frame one colour scale (a movie without it rescales each frame to its own
// maximum): each PNG is runtime::write_png of its raw frame over that range.
TEST_F(Fly, RangeColoursEveryFrameAlike) {
  fly("--path '" + dir_->file("path.json") +
      "' --frames 3 --backend cpu --range 1e-4,0.05 --raw '" + dir_->file("g%02d.npy") + "' -o '" +
      dir_->file("g%02d.png") + "'");
  auto bytes = [](const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  };
  for (int k = 0; k < 3; ++k) {
    char npy[32], png[32];
    std::snprintf(npy, sizeof npy, "g%02d.npy", k);
    std::snprintf(png, sizeof png, "g%02d.png", k);
    runtime::write_png(dir_->file("want.png"), runtime::read_npy(dir_->file(npy)), 1e-4, 0.05);
    EXPECT_EQ(bytes(dir_->file(png)), bytes(dir_->file("want.png"))) << "frame " << k;
    runtime::write_png(dir_->file("auto.png"), runtime::read_npy(dir_->file(npy)));
    EXPECT_NE(bytes(dir_->file(png)), bytes(dir_->file("auto.png"))) << "frame " << k;
  }
}

TEST_F(Fly, NodesStayCachedBetweenFrames) {
  const std::string path = " --path '" + dir_->file("still.json") + "' --frames 3 --raw '" +
                           dir_->file("s%d.npy") + "' --quality 0.5 --resident 0";
  const nlohmann::json cached = fly(path);
  const auto& f = cached["frames"];
  EXPECT_GT(f[0]["lod"]["pager"]["loaded"].get<int>(), 0);
  for (int k = 1; k < 3; ++k) {
    EXPECT_EQ(f[k]["lod"]["pager"]["loaded"].get<int>(), 0) << k;
    EXPECT_EQ(f[k]["lod"]["pager"]["hits"], f[k]["lod"]["nodes_selected"]) << k;
  }
  const std::uint64_t read = cached["summary"]["pager"]["nodes_read"].get<std::uint64_t>();
  EXPECT_EQ(read, f[0]["lod"]["pager"]["loaded"].get<std::uint64_t>());

  const nlohmann::json uncached = fly(path + " --cache 0");
  for (int k = 1; k < 3; ++k)
    EXPECT_GT(uncached["frames"][k]["lod"]["pager"]["loaded"].get<int>(), 0) << k;
  EXPECT_GT(uncached["summary"]["pager"]["nodes_read"].get<std::uint64_t>(), 2 * read);
}

TEST_F(Fly, StandInFramesNeverWait) {
  const nlohmann::json s =
      fly("--orbit --frames 3 --orbit-radius 12 --stand-ins --resident 0 "
          "--quality 0.5 --raw '" +
          dir_->file("o%d.npy") + "'");
  // A cold start: the first frame is drawn from the root alone while its nodes load.
  const auto& p0 = s["frames"][0]["lod"]["pager"];
  EXPECT_EQ(p0["loaded"].get<int>(), 0);
  EXPECT_GT(p0["stand_ins"].get<int>(), 0);
  EXPECT_EQ(p0["nodes_served"].get<int>(), 1);
}

TEST_F(Fly, VideoHoldsEveryFrame) {
  if (std::system("command -v ffmpeg > /dev/null 2>&1 && command -v ffprobe > /dev/null 2>&1"))
    GTEST_SKIP() << "ffmpeg is not installed (optional: apt-get install ffmpeg)";
  const std::string video = dir_->file("orbit.mp4");
  fly("--orbit --frames 5 --quality 4 -o '" + dir_->file("v%03d.png") + "' --video '" + video +
      "'");
  FILE* probe = ::popen(("ffprobe -v error -count_frames -show_entries stream=nb_read_frames,width "
                         "-of csv=p=0 '" +
                         video + "'")
                            .c_str(),
                        "r");
  ASSERT_NE(probe, nullptr);
  char line[128] = {};
  ASSERT_NE(std::fgets(line, sizeof line, probe), nullptr);
  ::pclose(probe);
  EXPECT_EQ(std::string(line).substr(0, 5), "96,5\n") << line;
}

TEST_F(Fly, BadPatternOrPathIsRefused) {
  auto run = [](const std::string& args) {
    return run_sphstream("fly '" + dir_->file("p.store") + "' --width 32 --height 32 " + args);
  };
  auto r = run("--orbit --frames 2 -o '" + dir_->file("frame.png") + "'");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("%04d"), std::string::npos) << r.err;
  std::ofstream(dir_->file("bad.json")) << R"({"keyframes": [{"time": 0, "eye": [0, 0]}]})";
  r = run("--path '" + dir_->file("bad.json") + "' -o '" + dir_->file("b%d.png") + "'");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("bad.json"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("keyframes.eye[0]"), std::string::npos) << r.err;
  EXPECT_FALSE(std::ifstream(dir_->file("b0.png")).good());
}

// --target-ms: a target no frame can miss keeps every frame at the quality asked; one no frame
// can meet coarsens the moving frames after the warm-up (λ above the asked 1, fewer particles);
// a still camera refines, frame by frame, to the cut at the quality asked, whatever the target.
// Every frame's budget, prediction and measurement are in the stats. (What the frame times are
// is not asserted here, on a shared machine: the model's fit is tested in
// tests/stream/frame_budget_test.cpp.)
TEST_F(Fly, FrameTimeTargetChoosesTheLevelOfDetail) {
  const std::string raw = " --raw '" + dir_->file("t%02d.npy") + "'";
  const std::string path = "--path '" + dir_->file("path.json") + "' --frames 6" + raw;
  const nlohmann::json loose = fly(path + " --target-ms 1e6");
  ASSERT_EQ(loose["frames"].size(), 6u);
  for (const auto& f : loose["frames"]) {
    ASSERT_TRUE(f.contains("budget"));
    EXPECT_EQ(f["budget"]["quality"].get<double>(), 1.0);
    EXPECT_DOUBLE_EQ(f["budget"]["target_seconds"].get<double>(), 1000.0);
    EXPECT_GT(f["budget"]["measured_seconds"].get<double>(), 0.0);
    EXPECT_GT(f["budget"]["predicted_seconds"].get<double>(), 0.0);
    // The error estimates (frame_stats.h): the cut's displacement and the column frame's 2D
    // levels' estimate.
    const auto& e = f["budget"]["error_estimate"];
    EXPECT_GE(e["cut_displacement_px_rms"].get<double>(), 0.0);
    EXPECT_GE(e["cut_displacement_px_max"].get<double>(),
              e["cut_displacement_px_rms"].get<double>());
    EXPECT_GE(e["coarse_mass_fraction"].get<double>(), 0.0);
    EXPECT_LE(e["coarse_mass_fraction"].get<double>(), 1.0);
    EXPECT_TRUE(e["lod_2d_rel_l2"].is_number());
  }
  const nlohmann::json tight = fly(path + " --target-ms 0.001");
  for (int k = 2; k < 6; ++k) {
    const auto& f = tight["frames"][k];
    EXPECT_GT(f["budget"]["quality"].get<double>(), 1.0) << "frame " << k;
    // A coarser cut moves more of the mass, and further.
    const auto& e = f["budget"]["error_estimate"];
    const auto& le = loose["frames"][k]["budget"]["error_estimate"];
    EXPECT_GT(e["cut_displacement_px_rms"].get<double>(),
              le["cut_displacement_px_rms"].get<double>())
        << "frame " << k;
    EXPECT_GT(e["coarse_mass_fraction"].get<double>(), le["coarse_mass_fraction"].get<double>())
        << "frame " << k;
    EXPECT_LT(f["particles_read"].get<double>(), loose["frames"][k]["particles_read"].get<double>())
        << "frame " << k;
    EXPECT_FALSE(f["budget"]["resting"].get<bool>());
  }
  const nlohmann::json still =
      fly("--path '" + dir_->file("still.json") + "' --frames 8 --target-ms 0.001" + raw);
  const auto& frames = still["frames"];
  for (int k = 2; k < 8; ++k) {
    EXPECT_TRUE(frames[k]["budget"]["resting"].get<bool>());
    EXPECT_GE(frames[k]["particles_read"].get<double>(),
              frames[k - 1]["particles_read"].get<double>());
  }
  EXPECT_EQ(frames[7]["budget"]["quality"].get<double>(), 1.0);
  EXPECT_EQ(frames[7]["particles_read"], loose["frames"][0]["particles_read"]);
  EXPECT_DOUBLE_EQ(
      frames[7]["budget"]["error_estimate"]["cut_displacement_px_rms"].get<double>(),
      loose["frames"][0]["budget"]["error_estimate"]["cut_displacement_px_rms"].get<double>());
  // The leaves (λ = 0) move nothing.
  const nlohmann::json exact = fly(path + " --quality 0 --target-ms 1e6");
  for (const auto& f : exact["frames"]) {
    EXPECT_EQ(f["budget"]["error_estimate"]["cut_displacement_px_rms"].get<double>(), 0.0);
    EXPECT_EQ(f["budget"]["error_estimate"]["coarse_mass_fraction"].get<double>(), 0.0);
  }
}

// dvr on the adaptive grid: a target below the grid's own cost coarsens the grid while the
// camera moves (grid_scale up to render_options.h's 8), and once it rests the grid and the cut
// refine back to the exact frame, `render` of that camera.
TEST_F(Fly, FrameTimeTargetCoarsensTheVolumeGrid) {
  std::ofstream(dir_->file("move-rest.json")) << R"({"keyframes": [
      {"time": 0, "eye": [0, 0, 12], "look_at": [0, 0, 0], "fov": 50},
      {"time": 1, "eye": [6, 3, 9]}, {"time": 2, "eye": [6, 3, 9]}, {"time": 3, "eye": [6, 3, 9]}]})";
  const std::string look = " --mode dvr --log --backend cpu --grid adaptive";
  const nlohmann::json f =
      fly("--path '" + dir_->file("move-rest.json") + "' --frames 22 --target-ms 0.001" + look +
          " --raw '" + dir_->file("v%02d.npy") + "'")["frames"];
  ASSERT_EQ(f.size(), 22u);  // frame k at t = k/7: moving up to t = 2 (Catmull-Rom), then still
  double scale = 1.0;
  for (int k = 0; k < 14; ++k) {  // moving: t < 2
    const auto& b = f[k]["budget"];
    EXPECT_FALSE(b["resting"].get<bool>());
    EXPECT_GE(b["grid_scale"].get<double>(), scale) << "frame " << k;
    scale = b["grid_scale"].get<double>();
    EXPECT_DOUBLE_EQ(b["grid_cell"].get<double>(), 0.75 * scale);
  }
  EXPECT_GE(scale, 4.0);
  for (int k = 15; k < 22; ++k) EXPECT_TRUE(f[k]["budget"]["resting"].get<bool>());
  const auto& last = f[21]["budget"];
  EXPECT_EQ(last["grid_scale"].get<double>(), 1.0);
  EXPECT_EQ(last["quality"].get<double>(), 1.0);
  const auto& cam = f[21]["camera"];
  ASSERT_EQ(run_sphstream("render '" + dir_->file("p.store") + "' --width 96 --height 96 --eye " +
                          vec(cam["eye"]) + " --look-at " + vec(cam["look_at"]) + " --up " +
                          vec(cam["up"]) + " --fov 50" + look + " --raw '" +
                          dir_->file("v-exact.npy") + "'")
                .exit_code,
            0);
  EXPECT_LT(runtime::relative_l2(runtime::read_npy(dir_->file("v21.npy")),
                                 runtime::read_npy(dir_->file("v-exact.npy"))),
            1e-6);
}

TEST_F(Fly, FrameTimeTargetNeedsAStore) {
  const auto r = run_sphstream("fly '" + dir_->file("p.hdf5") +
                               "' --width 32 --height 32 --orbit --frames 2 --target-ms 50 -o '" +
                               dir_->file("s%d.png") + "'");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("--target-ms needs a LOD store"), std::string::npos) << r.err;
}

// --gpu-cache on the GL backend: a still camera's frames after the first upload nothing (every
// node resident), an orbit's frames are those without the cache (the GPU places the footprints
// in float: ResidentColumn's bounds), the default is auto, and a bad size is refused naming the
// option.
TEST_F(Fly, GpuCacheKeepsNodesOnTheGpu) {
  const std::string still = " --backend gl --path '" + dir_->file("still.json") +
                            "' --frames 3 --quality 0.5 --gpu-cache 64M --raw '" +
                            dir_->file("c%d.npy") + "'";
  const nlohmann::json s = fly(still);
  const auto& f = s["frames"];
  EXPECT_GT(f[0]["extra"]["gpu_cache"]["uploaded_bytes"].get<std::uint64_t>(), 0u);
  for (int k = 1; k < 3; ++k) {
    EXPECT_EQ(f[k]["extra"]["uploaded_bytes"].get<std::uint64_t>(), 0u) << k;
    EXPECT_EQ(f[k]["extra"]["gpu_cache"]["hits"], f[k]["lod"]["pager"]["nodes_served"]) << k;
  }
  const std::string orbit = " --backend gl --orbit --frames 3 --orbit-radius 12 --quality 0.5";
  fly(orbit + " --gpu-cache 64M --raw '" + dir_->file("r%d.npy") + "'");
  const nlohmann::json host = fly(orbit + " --gpu-cache 0 --raw '" + dir_->file("h%d.npy") + "'");
  for (int k = 0; k < 3; ++k) {
    EXPECT_GT(host["frames"][k]["extra"]["uploaded_bytes"].get<std::uint64_t>(), 0u) << k;
    EXPECT_LT(raw_difference("r%d.npy", "h%d.npy", k), 3e-6) << "frame " << k;
  }
  // The default, auto: a quarter of the GPU's memory as its driver reports it, else (llvmpipe)
  // 1 GiB.
  const nlohmann::json automatic =
      fly(" --backend gl --path '" + dir_->file("still.json") + "' --frames 1 --quality 0.5 -o '" +
          dir_->file("a%d.png") + "'");
  const std::uint64_t capacity =
      automatic["frames"][0]["extra"]["gpu_cache"]["capacity_bytes"].get<std::uint64_t>();
  if (automatic["frames"][0]["device"].get<std::string>().find("llvmpipe") != std::string::npos) {
    EXPECT_EQ(capacity, std::uint64_t(1) << 30);
  } else {
    EXPECT_GT(capacity, 0u);
  }
  const auto bad =
      run_sphstream("fly '" + dir_->file("p.store") +
                    "' --width 32 --height 32 --orbit --frames 1 --gpu-cache lots -o '" +
                    dir_->file("b%d.png") + "'");
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.err.find("--gpu-cache"), std::string::npos) << bad.err;
}

// The volume modes keep their nodes on the GPU too, on either grid: a still camera's dvr frames
// after the first upload nothing, an orbit's are those without the cache (ResidentSlabs' bounds,
// 3e-6 rel. L2, at the same absorption: the default one is estimated in float, to 1e-5).
TEST_F(Fly, GpuCacheKeepsNodesInTheVolumeModes) {
  for (const std::string grid : {"full", "adaptive"}) {
    SCOPED_TRACE(grid);
    const std::string still = " --backend gl --mode dvr --grid " + grid + " --path '" +
                              dir_->file("still.json") + "' --frames 2 --quality 0.5 " +
                              "--gpu-cache 64M -o '" + dir_->file("v%d.png") + "'";
    const nlohmann::json s = fly(still);
    const auto& f = s["frames"];
    EXPECT_GT(f[0]["extra"]["gpu_cache"]["uploaded_bytes"].get<std::uint64_t>(), 0u);
    EXPECT_EQ(f[1]["extra"]["uploaded_bytes"].get<std::uint64_t>(), 0u);
    EXPECT_EQ(f[1]["extra"]["gpu_cache"]["hits"], f[1]["lod"]["pager"]["nodes_served"]);
    const std::string orbit = " --backend gl --mode dvr --grid " + grid +
                              " --orbit --frames 2 --orbit-radius 12 --quality 0.5 --absorption 1";
    fly(orbit + " --gpu-cache 64M --raw '" + dir_->file("vr%d.npy") + "'");
    const nlohmann::json host =
        fly(orbit + " --gpu-cache 0 --raw '" + dir_->file("vh%d.npy") + "'");
    for (int k = 0; k < 2; ++k) {  // full grid: measured 2.4e-7, 3.2e-7
      EXPECT_GT(host["frames"][k]["extra"]["uploaded_bytes"].get<std::uint64_t>(), 0u) << k;
      EXPECT_LT(raw_difference("vr%d.npy", "vh%d.npy", k), 3e-6) << "frame " << k;
    }
  }
}

}  // namespace
}  // namespace sphstream::test
