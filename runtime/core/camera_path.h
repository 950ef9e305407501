// CameraPath: a fly-through as keyframes in time, for `sphstream fly`.
//
// Eye and look-at follow cubic Hermite curves through the keyframes with Catmull-Rom tangents
// taken over time, m_i = (p_{i+1} − p_{i−1}) / (t_{i+1} − t_{i−1}) (one-sided at the ends): the
// path passes through every keyframe, is C¹ in time even for unevenly spaced keys, and motion at
// constant velocity is reproduced exactly. Up and fov are interpolated linearly (up then
// re-normalised). One keyframe is a still camera.
//
// JSON file form (`--path FILE`):
//   {"keyframes": [{"time": 0, "eye": [0,0,12], "look_at": [0,0,0], "up": [0,1,0], "fov": 50},
//                  {"time": 2, "eye": [8,0,8]}, ...]}
// time is required and strictly increasing; eye is required; look_at, up and fov default to
// the previous keyframe's (the first one's to [0,0,0], [0,1,0] and 45).
#pragma once

#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

namespace sphstream::runtime {

struct CameraKey {
  double time = 0.0;
  glm::dvec3 eye{0.0, 0.0, 5.0}, look_at{0.0}, up{0.0, 1.0, 0.0};
  double fov_y_deg = 45.0;
};

class CameraPath {
 public:
  // Throws std::invalid_argument for no keys or times that do not increase.
  explicit CameraPath(std::vector<CameraKey> keys);

  // Throws formats::InputError naming `source` and the keyframe and key at fault.
  static CameraPath from_json(const nlohmann::json& j, const std::string& source);
  static CameraPath load(const std::string& path);
  // A full turn around `centre` at `radius`, `elevation_deg` above the xz-plane (y up), from the
  // +z side, counter-clockwise seen from +y, over [0, 1).
  static CameraPath orbit(const glm::dvec3& centre, double radius, double elevation_deg,
                          double fov_y_deg);

  CameraKey at(double time) const;  // clamped to [start, end]
  double start() const { return start_; }
  double end() const { return end_; }
  const std::vector<CameraKey>& keys() const { return keys_; }
  // Times of `frames` frames spread over [start, end], both ends included (an orbit, whose end
  // is its start, excludes the end).
  std::vector<double> frame_times(int frames) const;

 private:
  std::vector<CameraKey> keys_;
  double start_, end_;   // the times the path covers (an orbit has keys beyond both ends)
  bool closed_ = false;  // orbit: the end is the start again
};

}  // namespace sphstream::runtime
