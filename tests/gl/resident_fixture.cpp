// Keyed sources, cached draws and the store of the resident-part tests (resident_fixture.h).
#include "gl/resident_fixture.h"

#include <cmath>

#include "formats/snapshot_reader.h"
#include "formats/store_reader.h"
#include "gl/gl_fixture.h"
#include "preprocess/store_build_fixture.h"

namespace sphstream::test {

std::unique_ptr<runtime::FrameSource> keyed_snapshot(const formats::ParticleBatch& batch,
                                                     bool density) {
  runtime::SourceOptions o;
  o.density = density;
  return std::make_unique<runtime::FrameSource>(
      std::make_shared<const formats::ParticleBatch>(batch), formats::SnapshotInfo{}, o);
}

runtime::FrameResult draw_frame(runtime::FrameSource& source, const runtime::Camera& cam,
                                const runtime::RenderSettings& s, std::uint64_t cache) {
  gl_renderer().set_gpu_cache(cache);
  const runtime::ViewTransform view(cam);
  const runtime::FrameRequest request{view, s, cam.z_near, cam.z_far, "test"};
  runtime::FrameResult r =
      runtime::render_frame(gl_renderer(), request, source.acquire(view, runtime::Fidelity::Exact));
  gl_renderer().set_gpu_cache(0);
  return r;
}

const nlohmann::json& cache_of(const runtime::FrameResult& r) {
  return r.render.stats.extra["gpu_cache"];
}

void draw_at_origin_and_far_away(int width, int height, bool density,
                                 const runtime::RenderSettings& s, runtime::FrameResult& at_origin,
                                 runtime::FrameResult& far_away) {
  const glm::dvec3 offset(1e9, -2e9, 1e9);
  formats::ParticleBatch far = plummer(20000);
  for (std::size_t i = 0; i < far.size(); ++i) {
    far.x[i] += offset.x;
    far.y[i] += offset.y;
    far.z[i] += offset.z;
  }
  const runtime::Camera cam = make_camera(width, height, {0.5, 0.2, 6.0}, {0, 0, 0}, 45.0);
  const runtime::Camera moved =
      make_camera(width, height, cam.eye + offset, cam.look_at + offset, cam.fov_y_deg);
  at_origin = draw_frame(*keyed_snapshot(plummer(20000), density), cam, s, kResidentCache);
  far_away = draw_frame(*keyed_snapshot(far, density), moved, s, kResidentCache);
}

runtime::FrameSource cosmological_box(bool density) {
  runtime::SourceOptions o;
  o.density = density;
  return runtime::FrameSource({std::string(SPHSTREAM_SHARED_DATA) + "/gadget2-lcdm-gas-z0.hdf5"},
                              o);
}

runtime::Camera box_camera(const runtime::FrameSource& box, int size) {
  const double side = box.periodic_box().size;
  const glm::dvec3 centre = box.periodic_box().lo + glm::dvec3(0.5 * side);
  return make_camera(size, size, centre + glm::dvec3(0.2, 0.1, 0.7) * side, centre, 45.0);
}

ScratchDir* ResidentStoreTest::dir_ = nullptr;

void ResidentStoreTest::SetUpTestSuite() {
  dir_ = new ScratchDir;
  preprocess::PreprocessConfig cfg;
  cfg.tree.leaf_capacity = 256;
  build_from_batch(make_particles({.n = 30000, .seed = 5}), store(), cfg);
}

void ResidentStoreTest::TearDownTestSuite() {
  delete dir_;
  dir_ = nullptr;
}

std::string ResidentStoreTest::store() { return dir_->file("s.store"); }

std::unique_ptr<runtime::FrameSource> ResidentStoreTest::source(bool density) {
  runtime::SourceOptions o;
  o.density = density;
  o.quality = 0.5;
  o.frame_bytes = std::uint64_t(1) << 30;
  o.cache_bytes = std::uint64_t(1) << 30;
  return std::make_unique<runtime::FrameSource>(std::vector<std::string>{store()}, o);
}

runtime::Camera ResidentStoreTest::camera(double turn, int size) {
  const formats::StoreReader s(store());
  const auto& h = s.header();
  const glm::dvec3 lo(h.data_lo[0], h.data_lo[1], h.data_lo[2]);
  const glm::dvec3 hi(h.data_hi[0], h.data_hi[1], h.data_hi[2]);
  const glm::dvec3 c = 0.5 * (lo + hi);
  const double r = 1.6 * glm::length(hi - lo);
  return make_camera(size, size, c + r * glm::dvec3(std::sin(turn), 0.3, std::cos(turn)), c, 40.0);
}

runtime::FrameResult ResidentStoreTest::frame(runtime::FrameSource& source, double turn, int size,
                                              const runtime::RenderSettings& s) {
  const runtime::Camera cam = camera(turn, size);
  const runtime::ViewTransform view(cam);
  return runtime::render_frame(gl_renderer(), {view, s, 0.0, 0.0, "test"},
                               source.acquire(view, runtime::Fidelity::Exact));
}

}  // namespace sphstream::test
