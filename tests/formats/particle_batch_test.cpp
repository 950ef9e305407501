// ParticleBatch column management: resize keeps "no density" meaning, append concatenates every
// column and refuses batches with different columns, column() finds core columns and fields.
#include <gtest/gtest.h>

#include <stdexcept>

#include "formats/particle_batch.h"

namespace sphstream::formats {
namespace {

ParticleBatch batch(std::size_t n, double base, bool density) {
  ParticleBatch b;
  for (std::size_t i = 0; i < n; ++i) {
    const double v = base + double(i);
    b.x.push_back(v);
    b.y.push_back(v + 0.5);
    b.z.push_back(v + 0.25);
    b.h.push_back(1 + v);
    b.mass.push_back(2 + v);
    if (density) b.density.push_back(3 + v);
    b.fields["T"].push_back(4 + v);
  }
  return b;
}

TEST(ParticleBatch, ResizeAppendColumn) {
  ParticleBatch b = batch(3, 0, false);
  b.resize(5);
  EXPECT_EQ(b.size(), 5u);
  EXPECT_EQ(b.fields.at("T").size(), 5u);
  EXPECT_FALSE(b.has_density());  // an absent density stays absent
  ParticleBatch d = batch(2, 0, true);
  d.resize(4);
  EXPECT_EQ(d.density.size(), 4u);

  ParticleBatch all = batch(0, 0, false);
  all.append(batch(3, 0, true));
  all.append(batch(2, 3, true));
  const ParticleBatch want = batch(5, 0, true);
  EXPECT_EQ(all.x, want.x);
  EXPECT_EQ(all.z, want.z);
  EXPECT_EQ(all.density, want.density);
  EXPECT_EQ(all.fields, want.fields);
  EXPECT_THROW(all.append(batch(1, 0, false)), std::invalid_argument);  // no density there
  ParticleBatch other = batch(1, 0, true);
  other.fields["U"] = {1.0};
  EXPECT_THROW(all.append(other), std::invalid_argument);

  EXPECT_EQ(all.column("SmoothingLength"), &all.h);
  EXPECT_EQ(all.column("Masses"), &all.mass);
  EXPECT_EQ(all.column("Density"), &all.density);
  EXPECT_EQ(all.column("T"), &all.fields.at("T"));
  EXPECT_EQ(all.column("nope"), nullptr);
  EXPECT_EQ(batch(2, 0, false).column("Density"), nullptr);
}

}  // namespace
}  // namespace sphstream::formats
