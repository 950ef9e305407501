#include "bench/bench_scene.h"

#include <benchmark/benchmark.h>

#include <cmath>

#include "generate/plummer.h"
#include "runtime/reference/reference_renderer.h"
#include "runtime/stream/frame_pipeline.h"

namespace sphstream::bench {

const Scene& plummer_scene(std::uint64_t n, int width) {
  static std::map<std::pair<std::uint64_t, int>, std::unique_ptr<Scene>> cache;
  auto& slot = cache[{n, width}];
  if (!slot) {
    gen::PlummerOptions o;
    o.n = n;
    const formats::ParticleBatch batch = gen::make_plummer(o);
    slot = std::make_unique<Scene>();
    slot->camera.eye = {0.0, 0.0, 6.0};
    slot->camera.look_at = {0.0, 0.0, 0.0};
    slot->camera.fov_y_deg = 40.0;
    slot->camera.width = slot->camera.height = width;
    slot->view = std::make_unique<runtime::ViewTransform>(slot->camera);
    // As the program prepares a frame: the camera sits inside the 50a-truncated sphere, so the
    // grid's evenly spaced zone near the eye applies (perspective_grid.h).
    runtime::PreparedFrame f = runtime::prepare_frame(
        {*slot->view, runtime::RenderSettings{}, 0.0, 0.0, "plummer"}, batch);
    slot->particles = std::move(f.particles);
    slot->depth = f.depth;
  }
  return *slot;
}

runtime::RenderSettings settings_for(runtime::RenderMode mode, const Scene& scene) {
  runtime::RenderSettings s;
  s.mode = mode;
  s.log_scale = mode == runtime::RenderMode::Dvr || mode == runtime::RenderMode::Mixed;
  s.tf = "magma";
  if (mode == runtime::RenderMode::Iso || mode == runtime::RenderMode::Mixed)
    s.iso_values = {0.05, 0.5};
  s.iso_opacity = 0.5;
  return runtime::resolve_settings(s, scene.particles, scene.depth);
}

const runtime::Image& reference_image(const std::string& key, const Scene& scene,
                                      const runtime::RenderSettings& settings) {
  static std::map<std::string, runtime::Image> cache;
  auto it = cache.find(key);
  if (it == cache.end()) {
    runtime::ReferenceRenderer ref;
    it = cache.emplace(key, ref.render({*scene.view, scene.particles, scene.depth, settings}).image)
             .first;
  }
  return it->second;
}

runtime::gl::GlRenderer& gl_renderer() {
  static runtime::gl::GlRenderer renderer;
  static const bool once = [] {
    benchmark::AddCustomContext("gl_renderer", renderer.device());
    return true;
  }();
  (void)once;
  return renderer;
}

}  // namespace sphstream::bench
