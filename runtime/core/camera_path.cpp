#include "runtime/core/camera_path.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>
#include <stdexcept>

#include "formats/input_error.h"

namespace sphstream::runtime {
namespace {

// Catmull-Rom tangent over time at key i of the values p(key).
template <class Get>
glm::dvec3 tangent(const std::vector<CameraKey>& k, std::size_t i, Get p) {
  const std::size_t a = i == 0 ? 0 : i - 1, b = i + 1 < k.size() ? i + 1 : i;
  return (p(k[b]) - p(k[a])) / (k[b].time - k[a].time);
}

template <class Get>
glm::dvec3 hermite(const std::vector<CameraKey>& k, std::size_t i, double t, Get p) {
  const double dt = k[i + 1].time - k[i].time;
  const double s = (t - k[i].time) / dt, s2 = s * s, s3 = s2 * s;
  return (2 * s3 - 3 * s2 + 1) * p(k[i]) + (s3 - 2 * s2 + s) * dt * tangent(k, i, p) +
         (-2 * s3 + 3 * s2) * p(k[i + 1]) + (s3 - s2) * dt * tangent(k, i + 1, p);
}

glm::dvec3 vec3(const nlohmann::json& v, const std::string& source, const std::string& what,
                int index) {
  if (!v.is_array() || v.size() != 3 || !v[0].is_number() || !v[1].is_number() || !v[2].is_number())
    throw formats::InputError(source, "keyframes." + what, index, "expected [x, y, z]");
  glm::dvec3 out(v[0].get<double>(), v[1].get<double>(), v[2].get<double>());
  if (!std::isfinite(out.x) || !std::isfinite(out.y) || !std::isfinite(out.z))
    throw formats::InputError(source, "keyframes." + what, index, "not finite");
  return out;
}

}  // namespace

CameraPath::CameraPath(std::vector<CameraKey> keys) : keys_(std::move(keys)) {
  if (keys_.empty()) throw std::invalid_argument("camera path: no keyframes");
  start_ = keys_.front().time;
  end_ = keys_.back().time;
  for (std::size_t i = 1; i < keys_.size(); ++i)
    if (!(keys_[i].time > keys_[i - 1].time))
      throw std::invalid_argument("camera path: keyframe " + std::to_string(i) +
                                  ": time must increase");
}

CameraPath CameraPath::from_json(const nlohmann::json& j, const std::string& source) {
  if (!j.is_object() || !j.contains("keyframes") || !j["keyframes"].is_array() ||
      j["keyframes"].empty())
    throw formats::InputError(source, "keyframes", -1, "expected a non-empty array");
  std::vector<CameraKey> keys;
  CameraKey last;
  int i = 0;
  for (const auto& k : j["keyframes"]) {
    CameraKey c = last;
    if (!k.is_object() || !k.contains("time") || !k["time"].is_number())
      throw formats::InputError(source, "keyframes.time", i, "missing or not a number");
    c.time = k["time"].get<double>();
    if (i > 0 && !(c.time > last.time))
      throw formats::InputError(source, "keyframes.time", i, "must increase");
    if (!k.contains("eye")) throw formats::InputError(source, "keyframes.eye", i, "missing");
    c.eye = vec3(k["eye"], source, "eye", i);
    if (k.contains("look_at")) c.look_at = vec3(k["look_at"], source, "look_at", i);
    if (k.contains("up")) c.up = vec3(k["up"], source, "up", i);
    if (k.contains("fov")) {
      if (!k["fov"].is_number() || !(k["fov"].get<double>() > 0) || !(k["fov"].get<double>() < 180))
        throw formats::InputError(source, "keyframes.fov", i, "expected degrees in (0, 180)");
      c.fov_y_deg = k["fov"].get<double>();
    }
    for (const auto& [key, value] : k.items())
      if (key != "time" && key != "eye" && key != "look_at" && key != "up" && key != "fov")
        throw formats::InputError(source, "keyframes." + key, i, "unknown key");
    keys.push_back(c);
    last = c;
    ++i;
  }
  return CameraPath(std::move(keys));
}

CameraPath CameraPath::load(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw formats::InputError(path, "", -1, "cannot open");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw formats::InputError(path, "", -1, std::string("not JSON: ") + e.what());
  }
  return from_json(j, path);
}

CameraPath CameraPath::orbit(const glm::dvec3& centre, double radius, double elevation_deg,
                             double fov_y_deg) {
  // Keys every 1/64 turn (Δ = 2π/64): between keys the Hermite curve dips inside the circle by
  // at most 9Δ⁴/384 = 2.2e-6 of the radius.
  constexpr int kKeys = 64;
  const double el = elevation_deg * std::numbers::pi / 180.0;
  std::vector<CameraKey> keys;
  for (int i = -1; i <= kKeys + 1; ++i) {
    const double t = double(i) / kKeys, phi = 2.0 * std::numbers::pi * t;
    CameraKey k;
    k.time = t;
    k.eye = centre + radius * glm::dvec3(std::cos(el) * std::sin(phi), std::sin(el),
                                         std::cos(el) * std::cos(phi));
    k.look_at = centre;
    k.fov_y_deg = fov_y_deg;
    keys.push_back(k);
  }
  // One key beyond each end, so the tangents at t = 0 and 1 are the periodic ones.
  CameraPath p(std::move(keys));
  p.start_ = 0.0;
  p.end_ = 1.0;
  p.closed_ = true;
  return p;
}

CameraKey CameraPath::at(double t) const {
  if (keys_.size() == 1) return keys_.front();
  t = std::clamp(t, start_, end_);
  std::size_t i = 0;
  while (i + 2 < keys_.size() && keys_[i + 1].time < t) ++i;
  const double s = (t - keys_[i].time) / (keys_[i + 1].time - keys_[i].time);
  CameraKey c;
  c.time = t;
  c.eye = hermite(keys_, i, t, [](const CameraKey& k) { return k.eye; });
  c.look_at = hermite(keys_, i, t, [](const CameraKey& k) { return k.look_at; });
  c.up = glm::normalize((1 - s) * keys_[i].up + s * keys_[i + 1].up);
  c.fov_y_deg = (1 - s) * keys_[i].fov_y_deg + s * keys_[i + 1].fov_y_deg;
  return c;
}

std::vector<double> CameraPath::frame_times(int frames) const {
  std::vector<double> t;
  if (frames <= 0) return t;
  const double span = end() - start();
  const int steps = closed_ ? frames : std::max(frames - 1, 1);
  for (int i = 0; i < frames; ++i) t.push_back(frames == 1 ? start() : start() + span * i / steps);
  return t;
}

}  // namespace sphstream::runtime
