// Shared fixtures of the benchmark suite: Plummer spheres made once per particle count, the
// standard camera, and the exact reference images the error counters are measured against.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>

#include "runtime/core/camera.h"
#include "runtime/core/image.h"
#include "runtime/core/render_settings.h"
#include "runtime/core/renderer.h"
#include "runtime/core/view_particles.h"
#include "runtime/gl/gl_renderer.h"

namespace sphstream::bench {

struct Scene {
  runtime::Camera camera;
  std::unique_ptr<runtime::ViewTransform> view;
  runtime::ViewParticles particles;
  runtime::DepthRange depth;
};

// A Plummer sphere of n particles (seed 1, a = 1, M = 1, kNN h with 64 neighbours) seen from
// (0, 0, 6) with a 40° field of view at width × width; cached.
const Scene& plummer_scene(std::uint64_t n, int width);

runtime::RenderSettings settings_for(runtime::RenderMode mode, const Scene& scene);

// The CPU reference's image for (scene, settings); cached by `key`.
const runtime::Image& reference_image(const std::string& key, const Scene& scene,
                                      const runtime::RenderSettings& settings);

// One GL renderer (and EGL context) for the whole run.
runtime::gl::GlRenderer& gl_renderer();

}  // namespace sphstream::bench
