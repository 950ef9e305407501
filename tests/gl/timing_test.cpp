// Timing of the report's reference scene (not part of CI: DISABLED_, run with
// --gtest_also_run_disabled_tests): a 1e5-particle Plummer sphere at 512², column and dvr,
// the camera inside the sphere's truncation radius with a given depth range [5a, 35a].
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>

#include "gl/gl_fixture.h"

namespace sphstream::test {
namespace {

TEST(GlTiming, DISABLED_Plummer1e5At512) {
  const auto& b = plummer(100000, 3, 50.0);
  for (auto mode : {runtime::RenderMode::Column, runtime::RenderMode::Dvr}) {
    runtime::RenderSettings s;
    s.mode = mode;
    // The sphere is truncated at 50a, so the camera at 20a is inside it; the depth range is
    // given (as a user would) rather than fitted down to the eye.
    runtime::Camera cam = make_camera(512, 512, {0, 0, 20});
    cam.z_near = 5.0;
    cam.z_far = 35.0;
    auto f = prepare(b, cam, s);
    for (int rep = 0; rep < 2; ++rep) {  // the first includes shader compilation
      const auto t0 = std::chrono::steady_clock::now();
      const auto g = gl_renderer().render(f->frame());
      const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::fprintf(stderr, "%s %s: %.3f s %s\n", runtime::mode_name(mode), rep ? "warm" : "cold", t,
                   g.stats.to_json().dump().c_str());
    }
  }
}

// The same sphere truncated at 5a, seen from outside (depth range fitted): the outer particles
// with supports of hundreds of cells are absent, the cost is dominated by the core.
TEST(GlTiming, DISABLED_Plummer1e5TruncatedAt512) {
  const int kSize =
      std::getenv("SPHSTREAM_TIMING_SIZE") ? std::atoi(std::getenv("SPHSTREAM_TIMING_SIZE")) : 512;
  const auto& b = plummer(100000, 3, 5.0);
  for (auto mode : {runtime::RenderMode::Column, runtime::RenderMode::Dvr}) {
    runtime::RenderSettings s;
    s.mode = mode;
    auto f = prepare(b, make_camera(kSize, kSize, {0, 0, 12}), s);
    for (int rep = 0; rep < 2; ++rep) {
      const auto t0 = std::chrono::steady_clock::now();
      const auto g = gl_renderer().render(f->frame());
      const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::fprintf(stderr, "truncated %s %s: %.3f s %s\n", runtime::mode_name(mode),
                   rep ? "warm" : "cold", t, g.stats.to_json().dump().c_str());
    }
  }
}

}  // namespace
}  // namespace sphstream::test
