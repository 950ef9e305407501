// `sphstream view` under a virtual X server (xvfb-run): the window shows exactly what
// `render -o` would write for the same camera. Skipped where xvfb-run is missing or the program
// was built without GLFW.
#include <gtest/gtest.h>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <sstream>

#include "integration/cli_fixture.h"
#include "runtime/core/image.h"

namespace sphstream::test {
namespace {

// Why `view` cannot be tested here, or "" when it can.
std::string cannot_open_windows() {
  if (std::system("command -v xvfb-run > /dev/null 2>&1"))
    return "xvfb-run is not installed (apt-get install xvfb)";
  if (run_sphstream("view --help").out.find("no GLFW") != std::string::npos)
    return "built without GLFW";
  return "";
}

// The largest difference in 8-bit levels between a grabbed frame and an RGB image.
int worst_level(const runtime::Image& grab, const std::vector<unsigned char>& rgb) {
  int worst = 0;
  for (std::size_t i = 0; i < rgb.size(); ++i)
    worst = std::max(worst, std::abs(int(std::lround(grab.pixels[i])) - int(rgb[i])));
  return worst;
}

TEST(View, WindowShowsWhatRenderWrites) {
  if (const std::string why = cannot_open_windows(); !why.empty()) GTEST_SKIP() << why;
  TempDir dir;
  const std::string snap = dir.file("p.hdf5");
  ASSERT_EQ(run_sphstream("generate plummer --n 5000 --truncate 5 -o '" + snap + "'").exit_code, 0);
  const std::string camera = " --width 96 --height 80 --eye 0.5,1,9 --look-at 0,0.2,0 --fov 45 ";
  ASSERT_EQ(run_sphstream("render '" + snap + "'" + camera + "--raw '" + dir.file("r.npy") + "'")
                .exit_code,
            0);
  const std::string cmd = "xvfb-run -a -s '-screen 0 640x480x24' " SPHSTREAM_BINARY " view '" +
                          snap + "'" + camera + "--frames 1 --grab '" + dir.file("g.npy") +
                          "' > '" + dir.file("log") + "' 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const runtime::Image shown = runtime::read_npy(dir.file("g.npy"));
  const runtime::Image rendered = runtime::read_npy(dir.file("r.npy"));
  ASSERT_EQ(shown.width, 96);
  ASSERT_EQ(shown.height, 80);
  ASSERT_EQ(shown.channels, 3);
  const std::vector<unsigned char> want = runtime::to_rgb8(rendered);
  // The orbit camera rebuilds the eye from distance and angles (rounding ~1e-15 of the
  // distance), which can move a colour across an 8-bit step in a few pixels: at most one level.
  int worst = 0;
  std::size_t off = 0;
  for (std::size_t i = 0; i < want.size(); ++i) {
    const int d = std::abs(int(std::lround(shown.pixels[i])) - int(want[i]));
    worst = std::max(worst, d);
    off += d > 0;
  }
  EXPECT_LE(worst, 1);
  EXPECT_LT(double(off) / want.size(), 0.01);
}

// --script drives the window as a user would (drags and keys through the same handlers): a full
// orbit turn (yaw 3·dx = 2π) comes back to the first image, moving shows previews from the
// store's resident nodes first, and key 2 switches to dvr, shown as `render --mode dvr` writes it.
TEST(View, ScriptedOrbitAndModeSwitch) {
  if (const std::string why = cannot_open_windows(); !why.empty()) GTEST_SKIP() << why;
  TempDir dir;
  const std::string snap = dir.file("p.hdf5"), store = dir.file("p.store");
  ASSERT_EQ(run_sphstream("generate plummer --n 5000 --truncate 5 -o '" + snap + "'").exit_code, 0);
  ASSERT_EQ(run_sphstream("preprocess '" + snap + "' -o '" + store + "'").exit_code, 0);
  std::ofstream(dir.file("script"))
      << "wait\ngrab " << dir.file("s0.npy") << "\norbit 2.0943951023931953 0\nwait\ngrab "
      << dir.file("s1.npy") << "\nkey 2\nwait\ngrab " << dir.file("s2.npy") << "\n";
  const std::string look = " --width 80 --height 64 --eye 0,1,11 --look-at 0,0,0 --fov 50 --log ";
  const std::string cmd = "xvfb-run -a -s '-screen 0 640x480x24' " SPHSTREAM_BINARY " view '" +
                          store + "'" + look + "--script '" + dir.file("script") + "' > '" +
                          dir.file("log") + "' 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  ASSERT_EQ(run_sphstream("render '" + store + "'" + look + "--mode dvr --raw '" +
                          dir.file("r.npy") + "'")
                .exit_code,
            0);
  const runtime::Image s0 = runtime::read_npy(dir.file("s0.npy"));
  const runtime::Image s1 = runtime::read_npy(dir.file("s1.npy"));
  std::vector<unsigned char> s0_bytes(s0.pixels.begin(), s0.pixels.end());
  EXPECT_LE(worst_level(s1, s0_bytes), 1);  // the orbit's rounding, as above
  EXPECT_LE(worst_level(runtime::read_npy(dir.file("s2.npy")),
                        runtime::to_rgb8(runtime::read_npy(dir.file("r.npy")))),
            1);
}

// A 20 000-particle Plummer sphere at `snap` and its LOD store at `store` (leaves of 256).
void make_store(const std::string& snap, const std::string& store) {
  ASSERT_EQ(run_sphstream("generate plummer --n 20000 --truncate 5 -o '" + snap + "'").exit_code,
            0);
  ASSERT_EQ(
      run_sphstream("preprocess '" + snap + "' -o '" + store + "' --leaf-capacity 256").exit_code,
      0);
}

// The quality keys change λ of a store's LOD cut: each '-' coarsens it by √2, each '+' refines it
// (they once changed a value the render thread never read). Eight '-' are λ = 16, shown as
// `render --quality 16` writes it (2% rel. L2 from λ = 1 here: at λ <= 2 this view's cut is all
// leaves); eight '+' more return to λ = 1.
TEST(View, QualityKeysChangeTheLodCut) {
  if (const std::string why = cannot_open_windows(); !why.empty()) GTEST_SKIP() << why;
  TempDir dir;
  const std::string snap = dir.file("p.hdf5"), store = dir.file("p.store");
  ASSERT_NO_FATAL_FAILURE(make_store(snap, store));
  {
    std::ofstream script(dir.file("script"));
    script << "wait\n";
    for (int k = 0; k < 8; ++k) script << "key -\n";
    script << "wait\ngrab " << dir.file("q16.npy") << "\n";
    for (int k = 0; k < 8; ++k) script << "key +\n";
    script << "wait\ngrab " << dir.file("q1.npy") << "\n";
  }
  const std::string look = " --width 96 --height 96 --eye 0,0,6 --look-at 0,0,0 --fov 50 ";
  const std::string cmd = "xvfb-run -a -s '-screen 0 640x480x24' " SPHSTREAM_BINARY " view '" +
                          store + "'" + look + "--script '" + dir.file("script") + "' > '" +
                          dir.file("log") + "' 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  for (const char* q : {"1", "16"})
    ASSERT_EQ(run_sphstream("render '" + store + "'" + look + "--quality " + q + " --raw '" +
                            dir.file(std::string("r") + q + ".npy") + "'")
                  .exit_code,
              0);
  auto worst_level = [](const runtime::Image& a, const runtime::Image& rendered) {
    const std::vector<unsigned char> b = runtime::to_rgb8(rendered);
    int worst = 0;
    for (std::size_t i = 0; i < b.size(); ++i)
      worst = std::max(worst, std::abs(int(std::lround(a.pixels[i])) - int(b[i])));
    return worst;
  };
  const runtime::Image q1 = runtime::read_npy(dir.file("q1.npy"));
  const runtime::Image q16 = runtime::read_npy(dir.file("q16.npy"));
  const runtime::Image r1 = runtime::read_npy(dir.file("r1.npy"));
  const runtime::Image r16 = runtime::read_npy(dir.file("r16.npy"));
  EXPECT_LE(worst_level(q16, r16), 1);
  EXPECT_LE(worst_level(q1, r1), 1);
  EXPECT_GT(worst_level(q16, r1), 2);  // λ = 16 is not λ = 1: the test can tell them apart
}

// --target-fps: the moving camera's previews are fitted to the frame rate (here an impossible
// one, so they are as coarse as the tree allows), and the camera at rest still gets the cut at
// the quality asked: after an orbit out and back, the frame shown is `render --quality 1`'s.
TEST(View, FrameRateTargetRestsOnTheExactCut) {
  if (const std::string why = cannot_open_windows(); !why.empty()) GTEST_SKIP() << why;
  TempDir dir;
  const std::string snap = dir.file("p.hdf5"), store = dir.file("p.store");
  ASSERT_NO_FATAL_FAILURE(make_store(snap, store));
  std::ofstream(dir.file("script"))
      << "wait\norbit 40 0\norbit 40 0\norbit -80 0\nwait\ngrab " << dir.file("g.npy") << "\n";
  const std::string look = " --width 96 --height 96 --eye 0,0,6 --look-at 0,0,0 --fov 50 ";
  const std::string cmd = "xvfb-run -a -s '-screen 0 640x480x24' " SPHSTREAM_BINARY " view '" +
                          store + "'" + look + "--target-fps 1e6 --script '" + dir.file("script") +
                          "' > '" + dir.file("log") + "' 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  ASSERT_EQ(run_sphstream("render '" + store + "'" + look + "--raw '" + dir.file("r.npy") + "'")
                .exit_code,
            0);
  const runtime::Image g = runtime::read_npy(dir.file("g.npy"));
  const std::vector<unsigned char> r = runtime::to_rgb8(runtime::read_npy(dir.file("r.npy")));
  int worst = 0;
  for (std::size_t i = 0; i < r.size(); ++i)
    worst = std::max(worst, std::abs(int(std::lround(g.pixels[i])) - int(r[i])));
  EXPECT_LE(worst, 1);
  // A snapshot has no levels of detail to fit: refused, naming the option.
  const std::string bad = "xvfb-run -a -s '-screen 0 640x480x24' " SPHSTREAM_BINARY " view '" +
                          snap + "'" + look + "--target-fps 30 > '" + dir.file("bad") + "' 2>&1";
  EXPECT_NE(std::system(bad.c_str()), 0);
  std::stringstream err;
  err << std::ifstream(dir.file("bad")).rdbuf();
  EXPECT_NE(err.str().find("--target-fps needs a LOD store"), std::string::npos) << err.str();
}

// H shows the heads-up display: an opaque panel of text in the top-left corner over the frame,
// the frame itself everywhere else; H again hides it.
// The part of the frame the heads-up display covers in `view SNAPSHOT ARGS`: the frame grabbed
// before H, with the panel and after a second H, compared pixel by pixel.
struct HudPanel {
  int right = 0, bottom = 0, text = 0, backdrop = 0;
  bool hidden_again = false;  // the third grab is the first
};
HudPanel hud_panel_of(const std::string& args) {
  TempDir dir;
  const std::string snap = dir.file("p.hdf5");
  EXPECT_EQ(run_sphstream("generate plummer --n 5000 -o '" + snap + "'").exit_code, 0);
  std::ofstream(dir.file("script"))
      << "wait\ngrab " << dir.file("a.npy") << "\nkey h\nwait\ngrab " << dir.file("b.npy")
      << "\nkey h\nwait\ngrab " << dir.file("c.npy") << "\n";
  const std::string cmd = "xvfb-run -a -s '-screen 0 800x600x24' " SPHSTREAM_BINARY " view '" +
                          snap + "' --width 320 --height 200 " + args + " --script '" +
                          dir.file("script") + "' > '" + dir.file("log") + "' 2>&1";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const runtime::Image a = runtime::read_npy(dir.file("a.npy"));
  const runtime::Image b = runtime::read_npy(dir.file("b.npy"));
  const runtime::Image c = runtime::read_npy(dir.file("c.npy"));
  EXPECT_EQ(a.pixels.size(), b.pixels.size());
  HudPanel p;
  p.hidden_again = a.pixels == c.pixels;
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) {
      bool differs = false;
      for (int k = 0; k < 3; ++k) differs = differs || a.at(x, y, k) != b.at(x, y, k);
      if (!differs) continue;
      p.right = std::max(p.right, x + 1);
      p.bottom = std::max(p.bottom, y + 1);
      p.text += b.at(x, y, 0) == 235.0f;
      p.backdrop += b.at(x, y, 0) == 40.0f;
    }
  return p;
}

TEST(View, HudKeyShowsAPanelOverTheFrame) {
  if (const std::string why = cannot_open_windows(); !why.empty()) GTEST_SKIP() << why;
  const HudPanel p = hud_panel_of("");
  EXPECT_TRUE(p.hidden_again);  // hidden again: the frame alone
  // A snapshot's eight lines of 12-pixel text (the last the column frame's LOD error estimate)
  // and 4-pixel margins from the top-left corner (scale 1 in a window narrower than 640); the
  // rest of the frame untouched.
  EXPECT_EQ(p.bottom, 8 * 12 + 2 * 4);
  EXPECT_GT(p.right, 100);
  EXPECT_GT(p.text, 500);
  EXPECT_GT(p.backdrop, p.text);
}

// With --gpu-cache on GL, one line more: the nodes resident on the GPU and the frame's upload.
TEST(View, HudShowsTheGpuNodeCache) {
  if (const std::string why = cannot_open_windows(); !why.empty()) GTEST_SKIP() << why;
  const HudPanel p = hud_panel_of("--backend gl --gpu-cache 64M");
  EXPECT_TRUE(p.hidden_again);
  EXPECT_EQ(p.bottom, 9 * 12 + 2 * 4);
}

// The HUD's text (script `hud FILE`) of a store's frames: the LOD quality asked and used, the
// cut's error estimate (lod_cut.h's displacement), the nodes and memory; two − keys (λ ×2)
// coarsen the cut, which then moves more of the mass further, and λ = 0 moves none.
int lines_starting(const std::vector<std::string>& lines, const std::string& start) {
  return int(std::count_if(lines.begin(), lines.end(),
                           [&](const std::string& l) { return l.rfind(start, 0) == 0; }));
}
TEST(View, HudTextNamesTheCutAndItsError) {
  if (const std::string why = cannot_open_windows(); !why.empty()) GTEST_SKIP() << why;
  TempDir dir;
  const std::string snap = dir.file("p.hdf5"), store = dir.file("p.store");
  ASSERT_NO_FATAL_FAILURE(make_store(snap, store));
  auto hud_after = [&](const std::string& keys, const std::string& quality) {
    std::ofstream(dir.file("script")) << "wait\n"
                                      << keys << "wait\nhud " << dir.file("h.txt") << "\n";
    const std::string cmd =
        "xvfb-run -a -s '-screen 0 640x480x24' " SPHSTREAM_BINARY " view '" + store +
        "' --width 96 --height 96 --eye 0,0,12 --look-at 0,0,0 --quality " + quality +
        " --script '" + dir.file("script") + "' > '" + dir.file("log") + "' 2>&1";
    EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
    std::vector<std::string> lines;
    std::ifstream in(dir.file("h.txt"));
    for (std::string l; std::getline(in, l);) lines.push_back(l);
    return lines;
  };
  // "cut error: mass moved R px RMS (max M), P% coarse" → {R, M, P}
  auto cut_error = [](const std::vector<std::string>& lines) {
    std::array<double, 3> v{-1, -1, -1};
    for (const std::string& l : lines)
      if (std::sscanf(l.c_str(), "cut error: mass moved %lf px RMS (max %lf), %lf%% coarse", &v[0],
                      &v[1], &v[2]) == 3)
        return v;
    ADD_FAILURE() << "no cut error line";
    return v;
  };
  const auto base = hud_after("", "1");
  ASSERT_GE(base.size(), 8u);
  EXPECT_NE(base[0].find("frames/s"), std::string::npos) << base[0];
  EXPECT_EQ(lines_starting(base, "LOD quality 1 (asked 1)"), 1);
  EXPECT_EQ(lines_starting(base, "nodes: "), 1);
  EXPECT_EQ(lines_starting(base, "memory: host "), 1);
  EXPECT_EQ(lines_starting(base, "2D LOD error "), 1);  // the column frame's estimate
  const auto coarse = hud_after("key -\nkey -\n", "1");
  EXPECT_EQ(lines_starting(coarse, "LOD quality 2 (asked 2)"), 1);
  const auto b = cut_error(base), c = cut_error(coarse);
  EXPECT_GT(c[0], b[0]);
  EXPECT_GE(c[1], b[1]);
  EXPECT_GT(c[2], b[2]);
  const auto e = cut_error(hud_after("", "0"));
  EXPECT_EQ(e[0], 0.0);
  EXPECT_EQ(e[2], 0.0);
}

// The camera keys and gestures through --script, read back from the HUD's camera line (`hud
// FILE`): from --eye 0,0,12 --look-at 0,0,0 (right +x, up +y, distance 12, a key's step 5 % of
// it), W/S dolly by a step, A/D, Q/E move eye and look-at together, R returns home, `dolly DY`
// scales the distance by e^{2 DY}, `pan DX DY` moves both by the distance times (−DX right +
// DY up); L toggles the log scale (the frame is then `render --log`'s) and P writes a
// screenshot of the window (a PNG of its size) into the working directory.
TEST(View, KeysAndGesturesMoveTheCamera) {
  if (const std::string why = cannot_open_windows(); !why.empty()) GTEST_SKIP() << why;
  TempDir dir;
  const std::string snap = dir.file("p.hdf5"), store = dir.file("p.store");
  ASSERT_NO_FATAL_FAILURE(make_store(snap, store));
  struct Step {
    std::string actions;
    glm::dvec3 eye, at;
  };
  const double d = 12.0, step = 0.05 * d;
  const Step steps[] = {
      {"", {0, 0, 12}, {0, 0, 0}},
      {"key w\n", {0, 0, 12 - step}, {0, 0, 0}},
      {"key r\nkey s\n", {0, 0, 12 + step}, {0, 0, 0}},
      {"key r\nkey a\n", {-step, 0, 12}, {-step, 0, 0}},
      {"key r\nkey d\n", {step, 0, 12}, {step, 0, 0}},
      {"key r\nkey q\n", {0, -step, 12}, {0, -step, 0}},
      {"key r\nkey e\n", {0, step, 12}, {0, step, 0}},
      {"key r\ndolly 0.1\n", {0, 0, 12 * std::exp(0.2)}, {0, 0, 0}},
      {"key r\npan 0.1 0.05\n", {-0.1 * d, 0.05 * d, 12}, {-0.1 * d, 0.05 * d, 0}},
      {"key r\n", {0, 0, 12}, {0, 0, 0}},
  };
  {
    std::ofstream script(dir.file("script"));
    for (std::size_t k = 0; k < std::size(steps); ++k)
      script << steps[k].actions << "wait\nhud " << dir.file(std::to_string(k) + ".hud") << "\n";
    script << "key 2\nkey l\nwait\ngrab " << dir.file("log.npy") << "\nkey p\nwait\n";
  }
  const std::string look = " --width 96 --height 96 --eye 0,0,12 --look-at 0,0,0 --fov 50 ";
  const std::string cmd = "cd '" + dir.file("") + "' && xvfb-run -a -s '-screen 0 640x480x24' " +
                          SPHSTREAM_BINARY " view '" + store + "'" + look + "--script '" +
                          dir.file("script") + "' > '" + dir.file("log") + "' 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  for (std::size_t k = 0; k < std::size(steps); ++k) {
    std::ifstream in(dir.file(std::to_string(k) + ".hud"));
    glm::dvec3 e(NAN), a(NAN);
    for (std::string l; std::getline(in, l);)
      std::sscanf(l.c_str(), "eye %lf,%lf,%lf look-at %lf,%lf,%lf", &e.x, &e.y, &e.z, &a.x, &a.y,
                  &a.z);
    // %.6g: six digits of 12.
    EXPECT_LT(glm::length(e - steps[k].eye), 1e-4) << "step " << k << ": " << steps[k].actions;
    EXPECT_LT(glm::length(a - steps[k].at), 1e-4) << "step " << k << ": " << steps[k].actions;
  }
  // L in dvr: the frame shown is `render --mode dvr --log`'s.
  ASSERT_EQ(run_sphstream("render '" + store + "'" + look + "--mode dvr --log --raw '" +
                          dir.file("r.npy") + "'")
                .exit_code,
            0);
  EXPECT_LE(worst_level(runtime::read_npy(dir.file("log.npy")),
                        runtime::to_rgb8(runtime::read_npy(dir.file("r.npy")))),
            1);
  // P: view-000.png, a PNG of the window's 96 × 96 (its IHDR's width and height, big-endian).
  std::ifstream png(dir.file("view-000.png"), std::ios::binary);
  unsigned char head[24] = {};
  png.read(reinterpret_cast<char*>(head), sizeof head);
  ASSERT_TRUE(png) << "no screenshot";
  EXPECT_EQ(std::string(reinterpret_cast<char*>(head) + 1, 3), "PNG");
  auto be32 = [&](int o) {
    return int(head[o]) << 24 | int(head[o + 1]) << 16 | int(head[o + 2]) << 8 | int(head[o + 3]);
  };
  EXPECT_EQ(be32(16), 96);
  EXPECT_EQ(be32(20), 96);
}

// Keys 1-4 switch the mode: with --iso given, 3 (iso), 4 (mixed) and 1 (column again) each show
// the frame `render --mode` of it writes; without iso values, 3 leaves the mode as it is.
TEST(View, ModeKeysShowWhatRenderWrites) {
  if (const std::string why = cannot_open_windows(); !why.empty()) GTEST_SKIP() << why;
  TempDir dir;
  const std::string snap = dir.file("p.hdf5"), store = dir.file("p.store");
  ASSERT_NO_FATAL_FAILURE(make_store(snap, store));
  const std::string look =
      " --width 80 --height 64 --eye 0,1,11 --look-at 0,0,0 --fov 50 --log --iso 0.05 ";
  const char* modes[] = {"iso", "mixed", "column"};
  std::ofstream(dir.file("script"))
      << "wait\nkey 3\nwait\ngrab " << dir.file("iso.npy") << "\nkey 4\nwait\ngrab "
      << dir.file("mixed.npy") << "\nkey 1\nwait\ngrab " << dir.file("column.npy") << "\n";
  const std::string cmd = "xvfb-run -a -s '-screen 0 640x480x24' " SPHSTREAM_BINARY " view '" +
                          store + "'" + look + "--script '" + dir.file("script") + "' > '" +
                          dir.file("log") + "' 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::vector<std::vector<unsigned char>> frames;
  for (const char* m : modes) {
    const std::string raw = dir.file(std::string(m) + "-render.npy");
    ASSERT_EQ(
        run_sphstream("render '" + store + "'" + look + "--mode " + m + " --raw '" + raw + "'")
            .exit_code,
        0);
    const std::vector<unsigned char> want = runtime::to_rgb8(runtime::read_npy(raw));
    EXPECT_LE(worst_level(runtime::read_npy(dir.file(std::string(m) + ".npy")), want), 1) << m;
    frames.push_back(want);
  }
  EXPECT_NE(frames[0], frames[1]);  // three different frames: the keys did switch
  EXPECT_NE(frames[1], frames[2]);
  // Without --iso, key 3 keeps the column frame.
  std::ofstream(dir.file("script2")) << "wait\nkey 3\nwait\ngrab " << dir.file("kept.npy") << "\n";
  const std::string plain = " --width 80 --height 64 --eye 0,1,11 --look-at 0,0,0 --fov 50 ";
  ASSERT_EQ(std::system(("xvfb-run -a -s '-screen 0 640x480x24' " SPHSTREAM_BINARY " view '" +
                         store + "'" + plain + "--script '" + dir.file("script2") + "' > '" +
                         dir.file("log2") + "' 2>&1")
                            .c_str()),
            0);
  ASSERT_EQ(run_sphstream("render '" + store + "'" + plain + "--raw '" + dir.file("c.npy") + "'")
                .exit_code,
            0);
  EXPECT_LE(worst_level(runtime::read_npy(dir.file("kept.npy")),
                        runtime::to_rgb8(runtime::read_npy(dir.file("c.npy")))),
            1);
}

// The frame `view` shows at rest after a scripted Ctrl + left drag of (0.25, 0.1) (`range`),
// grabbed: RGB levels as floats.
runtime::Image view_after_range_drag(const TempDir& dir, const std::string& snap,
                                     const std::string& look) {
  std::ofstream(dir.file("script"))
      << "wait\nrange 0.25 0.1\nwait\ngrab " << dir.file("g.npy") << "\n";
  const std::string cmd = "xvfb-run -a -s '-screen 0 640x480x24' " SPHSTREAM_BINARY " view '" +
                          snap + "'" + look + "--script '" + dir.file("script") + "' > '" +
                          dir.file("log") + "' 2>&1";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  return runtime::read_npy(dir.file("g.npy"));
}

// A Ctrl + left drag (script `range DX DY`) moves the transfer function's range: a quarter of its
// width up in log space and wider by e^{2·0.1}, from the automatic range the frame was drawn
// with; the frame at rest is then `render --range LO,HI` of that range.
TEST(View, RangeDragMovesTheTransferFunction) {
  if (const std::string why = cannot_open_windows(); !why.empty()) GTEST_SKIP() << why;
  TempDir dir;
  const std::string snap = dir.file("p.hdf5");
  ASSERT_EQ(run_sphstream("generate plummer --n 5000 -o '" + snap + "'").exit_code, 0);
  // dvr: the .npy holds the classified RGBA (a column .npy is the density, before the colormap).
  const std::string look =
      " --width 96 --height 96 --eye 0,0,6 --look-at 0,0,0 --fov 50 --mode dvr --log ";
  ASSERT_EQ(run_sphstream("render '" + snap + "'" + look + "--raw '" + dir.file("auto.npy") +
                          "' --stats '" + dir.file("auto.json") + "'")
                .exit_code,
            0);
  const nlohmann::json st = nlohmann::json::parse(std::ifstream(dir.file("auto.json")));
  const double lo = std::log(st["tf_range"][0].get<double>());
  const double hi = std::log(st["tf_range"][1].get<double>());
  const double centre = 0.5 * (lo + hi) + 0.25 * (hi - lo), half = 0.5 * (hi - lo) * std::exp(0.2);
  char range[128];
  std::snprintf(range, sizeof range, "%.17g,%.17g", std::exp(centre - half),
                std::exp(centre + half));
  ASSERT_EQ(run_sphstream("render '" + snap + "'" + look + "--range " + range + " --raw '" +
                          dir.file("moved.npy") + "'")
                .exit_code,
            0);
  const runtime::Image g = view_after_range_drag(dir, snap, look);
  EXPECT_LE(worst_level(g, runtime::to_rgb8(runtime::read_npy(dir.file("moved.npy")))), 1);
  EXPECT_GT(worst_level(g, runtime::to_rgb8(runtime::read_npy(dir.file("auto.npy")))),
            10);  // the drag changed the image
}

// The same drag on a column-density frame moves the range its colours span (log10 over four
// decades below the maximum at first), in log space: the frame at rest is to_rgb8 of the raw
// image over the moved range (the drag had moved the particles' density range, which column
// frames never used).
TEST(View, RangeDragMovesTheColumnColours) {
  if (const std::string why = cannot_open_windows(); !why.empty()) GTEST_SKIP() << why;
  TempDir dir;
  const std::string snap = dir.file("p.hdf5");
  ASSERT_EQ(run_sphstream("generate plummer --n 5000 -o '" + snap + "'").exit_code, 0);
  const std::string look = " --width 96 --height 96 --eye 0,0,6 --look-at 0,0,0 --fov 50 ";
  ASSERT_EQ(
      run_sphstream("render '" + snap + "'" + look + "--raw '" + dir.file("c.npy") + "'").exit_code,
      0);
  const runtime::Image column = runtime::read_npy(dir.file("c.npy"));
  const auto [lo0, hi0] = runtime::column_colour_range(column);
  const double lo = std::log(lo0), hi = std::log(hi0);
  const double centre = 0.5 * (lo + hi) + 0.25 * (hi - lo), half = 0.5 * (hi - lo) * std::exp(0.2);
  const runtime::Image g = view_after_range_drag(dir, snap, look);
  EXPECT_LE(
      worst_level(g, runtime::to_rgb8(column, std::exp(centre - half), std::exp(centre + half))),
      1);
  EXPECT_GT(worst_level(g, runtime::to_rgb8(column)), 10);  // the drag changed the image
}

}  // namespace
}  // namespace sphstream::test
