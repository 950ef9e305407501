// Shared fixtures of the GL tests (see gl_fixture.h).
#include "gl/gl_fixture.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>
#include <tuple>

#include "generate/plummer.h"
#include "runtime/cpu/cpu_renderer.h"
#include "runtime/reference/reference_renderer.h"

namespace sphstream::test {

runtime::gl::GlRenderer& gl_renderer() {
  static runtime::gl::GlRenderer renderer;
  return renderer;
}

const formats::ParticleBatch& plummer(std::uint64_t n, std::uint64_t seed, double truncation) {
  static std::map<std::tuple<std::uint64_t, std::uint64_t, double>, formats::ParticleBatch> cache;
  const auto key = std::make_tuple(n, seed, truncation);
  auto it = cache.find(key);
  if (it == cache.end()) {
    gen::PlummerOptions o;
    o.n = n;
    o.seed = seed;
    o.truncation = truncation;
    it = cache.emplace(key, gen::make_plummer(o)).first;
  }
  return it->second;
}

runtime::Camera make_camera(int width, int height, glm::dvec3 eye, glm::dvec3 look_at,
                            double fov_deg) {
  runtime::Camera c;
  c.eye = eye;
  c.look_at = look_at;
  c.fov_y_deg = fov_deg;
  c.width = width;
  c.height = height;
  return c;
}

runtime::RenderSettings column_settings(double lod_px) {
  runtime::RenderSettings s;
  s.mode = runtime::RenderMode::Column;
  s.splat_max_radius_px = lod_px;
  return s;
}

runtime::RenderSettings adaptive_settings(runtime::RenderMode mode) {
  runtime::RenderSettings s;
  s.mode = mode;
  s.grid = runtime::GridKind::Adaptive;
  s.grid_cell_factor = 1.0;
  s.iso_values = {0.02, 0.2};
  s.iso_opacity = 0.6;
  s.log_scale = true;
  return s;
}

std::unique_ptr<PreparedFrame> prepare(const formats::ParticleBatch& batch,
                                       const runtime::Camera& camera,
                                       const runtime::RenderSettings& settings) {
  const runtime::FrameRequest request{runtime::ViewTransform(camera), settings, camera.z_near,
                                      camera.z_far, "test scene"};
  return std::make_unique<PreparedFrame>(runtime::prepare_frame(request, batch));
}

std::vector<Rendered> render_all(const PreparedFrame& f) {
  std::vector<Rendered> out;
  out.push_back({"gl", gl_renderer().render(f.frame()).image});
  out.push_back({"cpu", runtime::cpu::CpuRenderer().render(f.frame()).image});
  out.push_back({"reference", runtime::ReferenceRenderer().render(f.frame()).image});
  return out;
}

double rel_l2(const std::vector<double>& a, const std::vector<double>& b) {
  double num = 0, den = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    num += (a[i] - b[i]) * (a[i] - b[i]);
    den += b[i] * b[i];
  }
  return std::sqrt(num / den);
}

ImageDiff compare(const runtime::Image& a, const runtime::Image& b, double threshold) {
  if (a.width != b.width || a.height != b.height || a.channels != b.channels)
    throw std::invalid_argument("compare: image shapes differ");
  if (runtime::first_non_finite(a) != a.pixels.size() ||
      runtime::first_non_finite(b) != b.pixels.size())
    throw std::invalid_argument("compare: an image holds NaN or Inf");
  if (std::all_of(b.pixels.begin(), b.pixels.end(), [](float v) { return v == 0.0f; }))
    throw std::invalid_argument("compare: the reference image is blank");
  ImageDiff d;
  double num = 0, den = 0, sum_abs = 0, peak = 0;
  std::size_t above = 0;
  const std::size_t pixels = std::size_t(a.width) * a.height;
  for (std::size_t p = 0; p < pixels; ++p) {
    bool over = false;
    for (int c = 0; c < a.channels; ++c) {
      const double x = a.pixels[p * a.channels + c], y = b.pixels[p * a.channels + c];
      const double e = std::fabs(x - y);
      num += e * e;
      den += y * y;
      sum_abs += e;
      d.max_abs = std::max(d.max_abs, e);
      peak = std::max(peak, std::fabs(y));
      over = over || e > threshold;
    }
    above += over;
  }
  d.rel_l2 = den > 0 ? std::sqrt(num / den) : std::sqrt(num);
  d.mean_abs = sum_abs / double(a.pixels.size());
  d.frac_above = double(above) / double(pixels);
  d.max_rel_peak = peak > 0 ? d.max_abs / peak : d.max_abs;
  return d;
}

}  // namespace sphstream::test
