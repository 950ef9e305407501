// The sphstream raw format (formats/RAW_FORMAT.md): write_raw -> read round trip, a file laid out
// by hand exactly as the document's numpy snippet writes it (columns in another order, a float32
// column), several files read as one, and the writer leaving nothing behind on failure.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <filesystem>

#include "formats/input_error.h"
#include "formats/raw_format.h"
#include "formats/snapshot_fixture.h"
#include "formats/snapshot_reader.h"

namespace sphstream::formats {
namespace {

ParticleBatch sample(std::size_t n, bool density) {
  ParticleBatch b;
  for (std::size_t i = 0; i < n; ++i) {
    const double t = double(i);
    b.x.push_back(1e9 + 0.1 * t);  // offset coordinates must survive as double
    b.y.push_back(std::sin(t));
    b.z.push_back(-t / 3);
    b.h.push_back(0.01 + 1e-3 * t);
    b.mass.push_back(1e-5 * (1 + t));
    if (density) b.density.push_back(2.0 + t);
    b.fields["Velocities.x"].push_back(std::cos(t));
    b.fields["InternalEnergy"].push_back(1e-110 * (1 + t));  // below float32's range
  }
  return b;
}

void expect_same(const ParticleBatch& a, const ParticleBatch& b) {
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.y, b.y);
  EXPECT_EQ(a.z, b.z);
  EXPECT_EQ(a.h, b.h);
  EXPECT_EQ(a.mass, b.mass);
  EXPECT_EQ(a.density, b.density);
  EXPECT_EQ(a.fields, b.fields);
}

TEST(RawFormat, RoundTrip) {
  test::TempDir dir;
  const ParticleBatch in = sample(1000, true);
  write_raw(dir.path("p.sphraw"), in);
  // Size as documented: 24-byte header, 32 bytes per column, 8 bytes per value.
  EXPECT_EQ(std::filesystem::file_size(dir.path("p.sphraw")), 24u + 32u * 8 + 8u * 8 * 1000);
  ReadOptions opt;
  opt.fields = {"*"};
  SnapshotInfo info;
  const ParticleBatch out = read_snapshot({dir.path("p.sphraw")}, opt, &info);
  EXPECT_EQ(info.format, "raw");
  EXPECT_EQ(info.count, 1000u);
  expect_same(in, out);

  // Without density; two files read as one.
  const ParticleBatch a = sample(10, false), b = sample(7, false);
  write_raw(dir.path("a.sphraw"), a);
  write_raw(dir.path("b.sphraw"), b);
  ParticleBatch both = a;
  both.append(b);
  const auto reader = open_snapshot({dir.path("a.sphraw"), dir.path("b.sphraw")}, opt);
  const ParticleBatch read_both = reader->read(0, 17);
  EXPECT_FALSE(read_both.has_density());
  expect_same(both, read_both);
}

// A file written exactly as the RAW_FORMAT.md snippet does, by hand.
std::vector<unsigned char> hand_written(const std::vector<std::string>& names,
                                        const std::vector<std::uint32_t>& types,
                                        const std::vector<std::vector<double>>& columns) {
  std::vector<unsigned char> out = {'S', 'P', 'H', 'S', 'R', 'A', 'W', 0};
  auto u32 = [&](std::uint32_t v) {
    for (int i = 0; i < 4; ++i) out.push_back(static_cast<unsigned char>(v >> (8 * i)));
  };
  auto u64 = [&](std::uint64_t v) {
    for (int i = 0; i < 8; ++i) out.push_back(static_cast<unsigned char>(v >> (8 * i)));
  };
  u32(1);
  u32(static_cast<std::uint32_t>(names.size()));
  u64(columns[0].size());
  for (std::size_t k = 0; k < names.size(); ++k) {
    std::string n = names[k];
    n.resize(24, '\0');
    out.insert(out.end(), n.begin(), n.end());
    u32(types[k]);
    u32(0);
  }
  for (std::size_t k = 0; k < names.size(); ++k)
    for (const double v : columns[k]) {
      if (types[k] == 1)
        u64(std::bit_cast<std::uint64_t>(v));
      else
        u32(std::bit_cast<std::uint32_t>(static_cast<float>(v)));
    }
  return out;
}

TEST(RawFormat, HandWrittenAnyColumnOrderAndFloat32) {
  test::TempDir dir;
  test::write_bytes(dir.path("u.dat"),
                    hand_written({"mass", "temperature", "z", "y", "x", "h"}, {1, 2, 1, 1, 1, 1},
                                 {{1, 2}, {300.5, 400.25}, {5, 6}, {3, 4}, {1, 2}, {0.5, 0.25}}));
  ReadOptions opt;
  opt.fields = {"temperature"};
  const ParticleBatch b = read_snapshot({dir.path("u.dat")}, opt);
  ASSERT_EQ(b.size(), 2u);
  EXPECT_EQ(b.x, (std::vector<double>{1, 2}));
  EXPECT_EQ(b.y, (std::vector<double>{3, 4}));
  EXPECT_EQ(b.z, (std::vector<double>{5, 6}));
  EXPECT_EQ(b.h, (std::vector<double>{0.5, 0.25}));  // stored in our convention, used as is
  EXPECT_EQ(b.mass, (std::vector<double>{1, 2}));
  EXPECT_FALSE(b.has_density());
  EXPECT_EQ(b.fields.at("temperature"), (std::vector<double>{300.5, 400.25}));

  // Missing required column; a file longer than its table says.
  test::write_bytes(dir.path("nomass.dat"),
                    hand_written({"x", "y", "z", "h"}, {1, 1, 1, 1}, {{1}, {2}, {3}, {4}}));
  std::string msg = test::input_error_message([&] { open_snapshot({dir.path("nomass.dat")}); });
  EXPECT_NE(msg.find("nomass.dat: mass:"), std::string::npos) << msg;
  auto bytes =
      hand_written({"x", "y", "z", "h", "mass"}, {1, 1, 1, 1, 1}, {{1}, {2}, {3}, {4}, {5}});
  bytes.push_back(0);
  test::write_bytes(dir.path("long.dat"), bytes);
  msg = test::input_error_message([&] { open_snapshot({dir.path("long.dat")}); });
  EXPECT_NE(msg.find("1 bytes after the last column"), std::string::npos) << msg;
}

TEST(RawFormat, WriterLeavesNothingOnFailure) {
  test::TempDir dir;
  ParticleBatch bad = sample(5, true);
  bad.fields["short"] = {1.0};
  EXPECT_THROW(write_raw(dir.path("bad.sphraw"), bad), std::invalid_argument);
  bad.fields.erase("short");
  bad.fields[std::string(25, 'n')] = std::vector<double>(5, 1.0);
  EXPECT_THROW(write_raw(dir.path("bad.sphraw"), bad), std::invalid_argument);
  EXPECT_TRUE(std::filesystem::is_empty(dir.path("")));
}

}  // namespace
}  // namespace sphstream::formats
