// CameraPath (runtime/core/camera_path.h): the Hermite path passes through its keyframes,
// reproduces constant-velocity motion exactly, is continuous in velocity across keys, an orbit
// stays on its circle, and bad JSON names the keyframe and key.
#include <gtest/gtest.h>

#include <cmath>

#include "formats/input_error.h"
#include "runtime/core/camera_path.h"

namespace sphstream::runtime {
namespace {

CameraKey key(double t, glm::dvec3 eye, glm::dvec3 look = glm::dvec3(0.0), double fov = 45.0) {
  CameraKey k;
  k.time = t;
  k.eye = eye;
  k.look_at = look;
  k.fov_y_deg = fov;
  return k;
}

TEST(CameraPath, PassesThroughEveryKeyframe) {
  const CameraPath p({key(0, {0, 0, 10}), key(1.5, {4, 1, 7}, {1, 0, 0}, 30), key(2, {6, -2, 3}),
                      key(5, {0, 5, -8}, {0, 1, 0}, 60)});
  for (const CameraKey& k : p.keys()) {
    const CameraKey c = p.at(k.time);
    EXPECT_EQ(c.eye, k.eye) << k.time;
    EXPECT_EQ(c.look_at, k.look_at) << k.time;
    EXPECT_DOUBLE_EQ(c.fov_y_deg, k.fov_y_deg) << k.time;
  }
  // Clamped outside [start, end].
  EXPECT_EQ(p.at(-1).eye, p.keys().front().eye);
  EXPECT_EQ(p.at(9).eye, p.keys().back().eye);
}

TEST(CameraPath, ConstantVelocityIsExactEvenForUnevenKeys) {
  // x(t) = (1, 2, 3) + t (2, -1, 0.5), keys at uneven times: every Catmull-Rom tangent is the
  // velocity, so the Hermite cubic is the line itself (to rounding).
  const glm::dvec3 x0(1, 2, 3), v(2, -1, 0.5);
  std::vector<CameraKey> keys;
  for (double t : {0.0, 0.3, 1.7, 2.0, 4.5}) keys.push_back(key(t, x0 + t * v));
  const CameraPath p(keys);
  for (double t = 0.0; t <= 4.5; t += 0.0913) {
    const glm::dvec3 e = p.at(t).eye, want = x0 + t * v;
    EXPECT_NEAR(glm::length(e - want), 0.0, 1e-12) << t;
  }
}

TEST(CameraPath, VelocityIsContinuousAcrossKeys) {
  const CameraPath p(
      {key(0, {0, 0, 10}), key(1, {5, 2, 6}), key(3, {-1, 4, 2}), key(4, {0, 0, 1})});
  for (double tk : {1.0, 3.0}) {
    const double d = 1e-6;
    const glm::dvec3 left = (p.at(tk).eye - p.at(tk - d).eye) / d;
    const glm::dvec3 right = (p.at(tk + d).eye - p.at(tk).eye) / d;
    // One-sided differences differ by O(d |x''|): |x''| is O(10) here.
    EXPECT_LT(glm::length(left - right), 1e-4) << tk;
  }
}

TEST(CameraPath, OrbitStaysOnItsCircle) {
  const glm::dvec3 c(1, -2, 3);
  const CameraPath p = CameraPath::orbit(c, 7.0, 30.0, 50.0);
  const std::vector<double> t = p.frame_times(40);
  ASSERT_EQ(t.size(), 40u);
  EXPECT_DOUBLE_EQ(t.front(), 0.0);
  EXPECT_LT(t.back(), 1.0);  // closed: the last frame is not the first again
  for (double s = 0.0; s < 1.0; s += 0.0071) {
    const CameraKey k = p.at(s);
    // Hermite with Catmull-Rom tangents through keys Δ = 2π/64 apart: the radius dips by
    // R (1 − cos(Δ/2) − sin Δ sin(Δ/2)/4) = R·9Δ⁴/384 + O(Δ⁶) = 2.2e-6 R mid-interval.
    EXPECT_NEAR(glm::length(k.eye - c), 7.0, 7.0 * 2.3e-6) << s;
    EXPECT_NEAR((k.eye - c).y, 7.0 * std::sin(30.0 * M_PI / 180.0), 1e-9) << s;
    EXPECT_LT(glm::length(k.look_at - c), 1e-12);  // constant, up to rounding
    EXPECT_DOUBLE_EQ(k.fov_y_deg, 50.0);
  }
  // Starts on +z and turns counter-clockwise seen from +y (towards +x first).
  EXPECT_GT(p.at(0.0).eye.z - c.z, 0.0);
  EXPECT_GT(p.at(0.05).eye.x - c.x, 0.0);
}

TEST(CameraPath, JsonKeyframesInheritAndBadOnesAreNamed) {
  const auto ok = nlohmann::json::parse(R"({"keyframes": [
      {"time": 0, "eye": [0, 0, 9], "look_at": [1, 1, 1], "fov": 35},
      {"time": 2, "eye": [9, 0, 0]}]})");
  const CameraPath p = CameraPath::from_json(ok, "path.json");
  EXPECT_EQ(p.keys()[1].look_at, glm::dvec3(1, 1, 1));
  EXPECT_DOUBLE_EQ(p.keys()[1].fov_y_deg, 35.0);
  auto message = [](const char* text) {
    try {
      CameraPath::from_json(nlohmann::json::parse(text), "path.json");
    } catch (const formats::InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message(R"({"keyframes": [{"time": 0, "eye": [0,0,1]}, {"time": 0, "eye": [1,0,0]}]})")
                .find("keyframes.time[1]"),
            std::string::npos);
  EXPECT_NE(message(R"({"keyframes": [{"time": 0, "eye": [0,0]}]})").find("keyframes.eye[0]"),
            std::string::npos);
  EXPECT_NE(message(R"({"keyframes": [{"time": 0, "eye": [0,0,1], "fvo": 3}]})")
                .find("keyframes.fvo[0]: unknown key"),
            std::string::npos);
  EXPECT_NE(message(R"({"frames": []})").find("path.json"), std::string::npos);
}

}  // namespace
}  // namespace sphstream::runtime
