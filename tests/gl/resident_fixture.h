// What the tests of frames over resident parts share (resident_column_test.cpp,
// resident_slabs_test.cpp): keyed sources, a frame drawn with or without a GPU node cache, and
// a small LOD store to fly over.
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <memory>
#include <string>

#include "formats/particle_batch.h"
#include "preprocess/particles_fixture.h"
#include "runtime/core/camera.h"
#include "runtime/stream/frame_pipeline.h"
#include "runtime/stream/frame_source.h"

namespace sphstream::test {

inline constexpr std::uint64_t kResidentCache = std::uint64_t(256) << 20;

// A snapshot held in memory, served as a file is (its parts keyed: SourceFrame::keys), with its
// densities or without.
std::unique_ptr<runtime::FrameSource> keyed_snapshot(const formats::ParticleBatch& batch,
                                                     bool density);

// One frame of `source` as render_frame draws it on the GL renderer, with a GPU node cache of
// `cache` bytes (0: none, the host-prepared frame), the camera's z_near/z_far as --near/--far.
runtime::FrameResult draw_frame(runtime::FrameSource& source, const runtime::Camera& cam,
                                const runtime::RenderSettings& s, std::uint64_t cache);

// The frame's GPU node cache figures (stats.extra.gpu_cache).
const nlohmann::json& cache_of(const runtime::FrameResult& r);

// The same frame drawn resident at the origin and 10⁹ away: the tests' Plummer sphere
// (20 000 particles) seen from (0.5, 0.2, 6), then every position and the camera moved by
// (1e9, −2e9, 1e9). Sets at_origin and far_away.
void draw_at_origin_and_far_away(int width, int height, bool density,
                                 const runtime::RenderSettings& s, runtime::FrameResult& at_origin,
                                 runtime::FrameResult& far_away);

// The shared data's cosmological box (GADGET-2, 32³ gas, periodic) with its densities or
// without, and a camera at (0.2, 0.1, 0.7) of its side from its centre, looking at it.
runtime::FrameSource cosmological_box(bool density);
runtime::Camera box_camera(const runtime::FrameSource& box, int size);

// A store of 30 000 particles (leaves of 256) built once for the suite, flown over from outside.
class ResidentStoreTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite();
  static void TearDownTestSuite();
  static std::string store();
  // λ = 0.5, caches of 1 GiB.
  static std::unique_ptr<runtime::FrameSource> source(bool density);
  // An orbit's camera `turn` radians round, size × size pixels.
  static runtime::Camera camera(double turn, int size);
  // One frame as the program draws it, the depth range fitted.
  static runtime::FrameResult frame(runtime::FrameSource& source, double turn, int size,
                                    const runtime::RenderSettings& s);

 private:
  static ScratchDir* dir_;
};

}  // namespace sphstream::test
