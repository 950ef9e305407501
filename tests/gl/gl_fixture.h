// Shared fixtures of the GL tests: one GlRenderer (one EGL context) for the whole executable,
// cached Plummer scenes (generate/plummer.h, fixed seeds) and frames prepared exactly as the
// program does it (view particles, fitted depth range, resolved settings), plus image metrics.
#pragma once

#include <memory>
#include <vector>

#include "formats/particle_batch.h"
#include "runtime/core/image.h"
#include "runtime/core/renderer.h"
#include "runtime/gl/gl_renderer.h"
#include "runtime/stream/frame_pipeline.h"

namespace sphstream::test {

runtime::gl::GlRenderer& gl_renderer();

// Plummer sphere (a = 1, M = 1) truncated at `truncation` a, cached by its arguments. The tests'
// default truncation (4a) keeps a camera at 8a outside every support unless a test moves it.
const formats::ParticleBatch& plummer(std::uint64_t n, std::uint64_t seed = 7,
                                      double truncation = 4.0);

runtime::Camera make_camera(int width, int height, glm::dvec3 eye = {0.0, 0.0, 8.0},
                            glm::dvec3 look_at = {0.0, 0.0, 0.0}, double fov_deg = 45.0);

// Column-mode settings with the 2D level of detail at lod_px (0: exact), the rest default.
runtime::RenderSettings column_settings(double lod_px);
// Volume-mode settings on the adaptive grid with c = 1 (coarser than the default: more levels
// and seams in the tests' scenes), iso values 0.02 and 0.2 at opacity 0.6, log scale.
runtime::RenderSettings adaptive_settings(runtime::RenderMode mode);

// The frame as the program prepares it (runtime::prepare_frame), with the camera's z_near/z_far
// as --near/--far (0: fitted to the particles).
using runtime::PreparedFrame;
std::unique_ptr<PreparedFrame> prepare(const formats::ParticleBatch& batch,
                                       const runtime::Camera& camera,
                                       const runtime::RenderSettings& settings);

// The frame drawn by every backend: gl, cpu and reference, in that order.
struct Rendered {
  const char* name;
  runtime::Image image;
};
std::vector<Rendered> render_all(const PreparedFrame& f);

struct ImageDiff {
  double rel_l2 = 0;        // ‖a − b‖₂ / ‖b‖₂ over all channels
  double max_abs = 0;       // max |a − b|
  double mean_abs = 0;      // mean |a − b| over pixel channels
  double frac_above = 0;    // fraction of pixels with some channel |a − b| > threshold
  double max_rel_peak = 0;  // max |a − b| / max |b|
};
// Throws std::invalid_argument (failing the test) when either image holds NaN/Inf or the
// reference `b` is blank (all 0): two black images would compare equal, so a test built on
// compare() would pass with both renderers broken. A test of an empty view checks blankness itself.
ImageDiff compare(const runtime::Image& a, const runtime::Image& b, double threshold = 0.0);

// ‖a − b‖₂ / ‖b‖₂ of two sample vectors (GridSamples columns) of equal length.
double rel_l2(const std::vector<double>& a, const std::vector<double>& b);

}  // namespace sphstream::test
