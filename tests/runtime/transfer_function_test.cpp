// Colormaps (colormap.h) and transfer functions (transfer_function.h): anchors, JSON parsing and
// its error messages, the baked table and the GPU-style lookup.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include "runtime/core/colormap.h"
#include "runtime/core/transfer_function.h"

namespace sphstream::runtime {
namespace {

TEST(Colormap, KnownMapsAndEndpoints) {
  for (const char* name :
       {"viridis", "magma", "inferno", "plasma", "cividis", "gray", "hot", "coolwarm"}) {
    ASSERT_TRUE(has_colormap(name)) << name;
    const auto anchors = colormap_anchors(name);
    EXPECT_EQ(anchors.front(), 0.0);
    EXPECT_EQ(anchors.back(), 1.0);
    for (double t = 0.0; t <= 1.0; t += 0.01)
      for (double c : sample_colormap(name, t)) {
        EXPECT_GE(c, 0.0);
        EXPECT_LE(c, 1.0);
      }
  }
  EXPECT_FALSE(has_colormap("jet2"));
  EXPECT_THROW(sample_colormap("jet2", 0.5), std::invalid_argument);
  // gray is t → (t, t, t), clamped.
  for (double t : {0.0, 0.25, 0.7, 1.0}) EXPECT_DOUBLE_EQ(sample_colormap("gray", t)[1], t);
  EXPECT_EQ(sample_colormap("gray", -1.0)[0], 0.0);
  EXPECT_EQ(sample_colormap("gray", 2.0)[2], 1.0);
  // Perceptual maps run dark to bright.
  for (const char* name : {"viridis", "magma", "inferno", "plasma", "cividis"}) {
    const auto lo = sample_colormap(name, 0.0), hi = sample_colormap(name, 1.0);
    EXPECT_LT(lo[0] + lo[1] + lo[2], hi[0] + hi[1] + hi[2]) << name;
  }
}

TEST(TransferFunction, FromColormapNameRampsOpacity) {
  const auto tf = TransferFunction::from_spec("magma");
  for (double t : {0.0, 0.1, 0.5, 0.93, 1.0}) {
    const Rgba v = tf.sample(t);
    const Rgb c = sample_colormap("magma", t);
    EXPECT_NEAR(v[3], t, 1e-15);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(v[k], c[k], 1e-15);
  }
}

class TransferFunctionFile : public ::testing::Test {
 protected:
  std::string write(const std::string& body) {
    const auto dir = std::filesystem::temp_directory_path();
    path_ = (dir /
             ("sphstream_tf_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
              "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name() + ".json"))
                .string();
    std::ofstream(path_) << body;
    return path_;
  }
  void TearDown() override {
    if (!path_.empty()) std::filesystem::remove(path_);
  }
  // The message of the std::invalid_argument from_spec throws ("" if none).
  std::string error_of(const std::string& body) {
    const std::string p = write(body);
    try {
      TransferFunction::from_spec(p);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  }
  std::string path_;
};

TEST_F(TransferFunctionFile, PointsArePiecewiseLinear) {
  const auto tf = TransferFunction::from_spec(write(R"({"points": [
      {"t": 0.0, "rgb": [0, 0, 0], "alpha": 0.0},
      {"t": 0.5, "rgb": [1, 0, 0.5], "alpha": 0.2},
      {"t": 1.0, "rgb": [1, 1, 1], "alpha": 1}]})"));
  const Rgba a = tf.sample(0.25);
  EXPECT_NEAR(a[0], 0.5, 1e-15);
  EXPECT_NEAR(a[2], 0.25, 1e-15);
  EXPECT_NEAR(a[3], 0.1, 1e-15);
  const Rgba b = tf.sample(0.75);
  EXPECT_NEAR(b[1], 0.5, 1e-15);
  EXPECT_NEAR(b[3], 0.6, 1e-15);
  EXPECT_EQ(tf.sample(-3.0)[3], 0.0);
  EXPECT_EQ(tf.sample(7.0)[3], 1.0);
}

TEST_F(TransferFunctionFile, ColormapWithOpacityPoints) {
  const auto tf = TransferFunction::from_spec(write(
      R"({"colormap": "viridis", "alpha": [[0.0, 0.0], [0.4, 0.0], [0.4, 0.5], [1.0, 1.0]]})"));
  for (double t : {0.0, 0.2, 0.39, 0.41, 0.6, 0.9, 1.0}) {
    const Rgba v = tf.sample(t);
    const Rgb c = viridis(t);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(v[k], c[k], 1e-15) << t;
    const double alpha = t < 0.4 ? 0.0 : 0.5 + (t - 0.4) / 0.6 * 0.5;
    EXPECT_NEAR(v[3], alpha, 1e-12) << t;
  }
}

TEST_F(TransferFunctionFile, ErrorsNameTheFileAndTheEntry) {
  auto expect_error = [&](const std::string& body, const std::string& entry) {
    const std::string msg = error_of(body);
    EXPECT_NE(msg.find(path_), std::string::npos) << msg;
    EXPECT_NE(msg.find(entry), std::string::npos) << "expected '" << entry << "' in: " << msg;
  };
  expect_error(R"({"points": [{"t": 0, "rgb": [0,0,0], "alpha": 0}, {"t": 1.5, "rgb": [1,1,1],
      "alpha": 1}]})",
               "points[1].t");
  expect_error(R"({"points": [{"t": 0, "rgb": [0,0], "alpha": 0}]})", "points[0].rgb");
  expect_error(R"({"points": [{"t": 0, "rgb": [0,0,"x"], "alpha": 0}]})", "points[0].rgb[2]");
  expect_error(R"({"points": [{"t": 0, "rgb": [0,0,0]}]})", "points[0].alpha");
  expect_error(R"({"points": [{"t": 0.5, "rgb": [0,0,0], "alpha": 0},
      {"t": 0.2, "rgb": [0,0,0], "alpha": 0}]})",
               "points[1].t");
  expect_error(R"({"points": []})", "points");
  expect_error(R"({"colormap": "nosuchmap"})", "colormap");
  expect_error(R"({"colormap": "magma", "alpha": [[0, 0], [0.5]]})", "alpha[1]");
  expect_error(R"({"colormap": "magma", "alpha": [[0, 0], [0.5, -0.1]]})", "alpha[1][1]");
  expect_error(R"({"colour": "magma"})", "colour");
  expect_error(R"({"points": [ )", "invalid JSON");
  EXPECT_THROW(TransferFunction::from_spec("/nonexistent/tf.json"), std::invalid_argument);
}

TEST(TransferFunction, BakedLookupInterpolatesLinearly) {
  const auto tf = TransferFunction::from_spec("viridis");
  const auto baked = tf.bake(9);
  ASSERT_EQ(baked.size(), 36u);
  // Entries at t_i = i/(n−1).
  for (int i = 0; i < 9; ++i)
    for (int k = 0; k < 4; ++k) EXPECT_FLOAT_EQ(baked[i * 4 + k], float(tf.sample(i / 8.0)[k]));
  // Halfway between entries 2 and 3.
  const Rgba mid = sample_baked(baked, 2.5 / 8.0);
  EXPECT_NEAR(mid[3], 0.5 * (baked[11] + baked[15]), 1e-12);
  // Clamped to the edges; −inf (log scale of a non-positive value) is the first entry.
  EXPECT_EQ(sample_baked(baked, -std::numeric_limits<double>::infinity())[0], baked[0]);
  EXPECT_EQ(sample_baked(baked, 5.0)[3], baked[35]);
  // Gray is linear, so the baked lookup is exact up to float rounding.
  const auto gray = TransferFunction::from_spec("gray").bake();
  for (double t : {0.0, 0.123456, 0.5, 0.999}) EXPECT_NEAR(sample_baked(gray, t)[1], t, 1e-7);
}

TEST(TransferFunction, CoordinateLinearAndLog) {
  RenderSettings s;
  s.range_min = 2.0;
  s.range_max = 6.0;
  EXPECT_DOUBLE_EQ(tf_coordinate(3.0, s), 0.25);
  EXPECT_DOUBLE_EQ(tf_coordinate(8.0, s), 1.5);  // unclamped
  s.log_scale = true;
  s.range_min = 1e-2;
  s.range_max = 1e2;
  EXPECT_NEAR(tf_coordinate(1.0, s), 0.5, 1e-15);
  EXPECT_NEAR(tf_coordinate(1e-3, s), -0.25, 1e-15);
  EXPECT_EQ(tf_coordinate(0.0, s), -std::numeric_limits<double>::infinity());
  EXPECT_EQ(tf_coordinate(-1.0, s), -std::numeric_limits<double>::infinity());
}

}  // namespace
}  // namespace sphstream::runtime
