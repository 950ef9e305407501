// ParticleColumns (formats/particle_columns.h): typed strided columns read where they lie, and
// their validation, against the values written into them by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "formats/input_error.h"
#include "formats/particle_columns.h"

namespace sphstream::formats {
namespace {

// Rows of (float id, float x, float y, float z, double h): 24 bytes, so the double lies at an
// offset of 16 in each row and the floats are 24 bytes apart, as a NumPy structured array or a
// column of a wider array holds them.
struct Row {
  float id, x, y, z;
  double h;
};

TEST(ParticleColumns, ReadStridedFloatAndDoubleColumnsWithTheirScale) {
  std::vector<Row> rows;
  for (int i = 0; i < 5; ++i)
    rows.push_back({float(i), 0.5f * i, -1.25f * i, 3.0f + i, 0.1 * (i + 1)});
  ParticleColumns c;
  c.count = rows.size();
  c.x = ColumnView::of(&rows[0].x, sizeof(Row));
  c.y = ColumnView::of(&rows[0].y, sizeof(Row));
  c.z = ColumnView::of(&rows[0].z, sizeof(Row));
  c.h = ColumnView::of(&rows[0].h, sizeof(Row), 0.5);  // GADGET's support radius: h = H/2
  c.mass = ColumnView::constant(2e-3);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(c.x[i], double(rows[i].x));
    EXPECT_EQ(c.y[i], double(rows[i].y));
    EXPECT_EQ(c.z[i], double(rows[i].z));
    EXPECT_EQ(c.h[i], 0.5 * rows[i].h);
    EXPECT_EQ(c.mass[i], 2e-3);
  }
  // Blocks as the values one by one: strided floats, strided scaled doubles, a constant, and
  // contiguous floats and doubles.
  const std::vector<float> floats = {1.5f, -2.0f, 3.25f, 1e-30f, 7.0f};
  const std::vector<double> doubles = {1e300, -2.5, 0.125, 3.0, -0.0};
  const ColumnView columns[] = {c.x, c.h, c.mass, ColumnView::of(floats.data()),
                                ColumnView::of(doubles.data(), sizeof(double), 4.0)};
  for (const ColumnView& column : columns) {
    double block[4] = {-1, -1, -1, -1};
    column.read(1, 3, block);
    for (std::size_t k = 0; k < 3; ++k) EXPECT_EQ(block[k], column[1 + k]);
    EXPECT_EQ(block[3], -1.0);  // nothing past the block written
  }
  EXPECT_EQ(c.x.doubles(), nullptr);  // float: no plain double array
  EXPECT_EQ(c.h.doubles(), nullptr);  // strided and scaled
  EXPECT_NO_THROW(validate_columns(c, "rows", {}));
}

TEST(ParticleColumns, OfABatchArePlainArrays) {
  ParticleBatch b;
  b.x = {1, 2}, b.y = {3, 4}, b.z = {5, 6}, b.h = {0.1, 0.2}, b.mass = {1, 1};
  const ParticleColumns c = columns_of(b);
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c.x.doubles(), b.x.data());
  EXPECT_EQ(c.h.doubles(), b.h.data());
  const ParticleBatch copy = to_batch(c);
  EXPECT_EQ(copy.x, b.x);
  EXPECT_EQ(copy.z, b.z);
  EXPECT_EQ(copy.h, b.h);
  EXPECT_EQ(copy.mass, b.mass);
}

// Doubles at an odd byte offset (HDF5 may place a dataset's raw data anywhere) are read with
// memcpy, not as a plain array.
TEST(ParticleColumns, MisalignedDoublesAreNotAPlainArray) {
  std::vector<unsigned char> bytes(1 + 4 * sizeof(double));
  const double values[4] = {1.5, -2.25, 1e300, 3.0};
  std::memcpy(bytes.data() + 1, values, sizeof values);
  const auto* at = reinterpret_cast<const double*>(bytes.data() + 1);
  const ColumnView c = ColumnView::of(at);
  EXPECT_EQ(c.doubles(), nullptr);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(c[i], values[i]);
  const ColumnView aligned = ColumnView::of(values);
  EXPECT_EQ(aligned.doubles(), values);
}

// The first bad value of the first bad column, named as validate_particles names it.
TEST(ParticleColumns, ValidationNamesTheColumnAndTheFirstBadIndex) {
  std::vector<float> pos(3 * 6, 1.0f), h(6, 0.1f), m(6, 1.0f);
  ColumnLabels labels;
  labels.position = "positions";
  labels.h = "smoothing_lengths";
  labels.mass = "masses";
  ParticleColumns c{6,
                    ColumnView::of(&pos[0], 12),
                    ColumnView::of(&pos[1], 12),
                    ColumnView::of(&pos[2], 12),
                    ColumnView::of(h.data()),
                    ColumnView::of(m.data()),
                    ColumnView()};
  auto message = [&] {
    try {
      validate_columns(c, "arrays", labels);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(message(), "");
  m[5] = 0.0f;
  h[4] = -1.0f;
  EXPECT_NE(message().find("smoothing_lengths[4]"), std::string::npos) << message();
  pos[3 * 2 + 1] = std::numeric_limits<float>::quiet_NaN();  // y of particle 2
  EXPECT_NE(message().find("positions[2]"), std::string::npos) << message();
  EXPECT_NE(message().find("position y"), std::string::npos) << message();
  pos[3 * 2 + 1] = 1.0f, h[4] = 0.1f;
  EXPECT_NE(message().find("masses[5]"), std::string::npos) << message();
}

}  // namespace
}  // namespace sphstream::formats
