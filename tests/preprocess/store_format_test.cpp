// The store file format: checksums against published XXH64 values, the round trip of every
// attribute within the stated bounds, and refusal of damaged, truncated, foreign and
// future-version files.
#include <gtest/gtest.h>

#include <cfloat>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "formats/input_error.h"
#include "formats/store_checksum.h"
#include "formats/store_reader.h"
#include "formats/store_writer.h"
#include "particles_fixture.h"

namespace sphstream {
namespace {

using formats::NodeRecord;

TEST(StoreChecksum, MatchesPublishedXxh64Values) {
  // Reference values published with xxHash / python-xxhash (seed 0).
  EXPECT_EQ(formats::xxh64("", 0), 0xEF46DB3751D8E999ull);
  EXPECT_EQ(formats::xxh64("abc", 3), 0x44BC2CF5AD770999ull);
  const char* s = "Nobody inspects the spammish repetition";  // 39 bytes: the 32-byte stripe path
  EXPECT_EQ(formats::xxh64(s, std::strlen(s)), 0xFBCEA83C8A378BF1ull);
}

// One leaf node holding `p`, written and committed.
void write_single_node(const std::string& path, const formats::ParticleBatch& p) {
  formats::StoreWriter w(path, formats::schema_for(p));
  NodeRecord rec;
  for (int a = 0; a < 3; ++a) {
    rec.lo[a] = -1e10;
    rec.hi[a] = 1e10;
  }
  rec.flags = 1;
  rec.subtree_count = p.size();
  for (double m : p.mass) rec.mass += m;
  for (double h : p.h) rec.scale = std::max(rec.scale, h);
  w.write_node(p, rec);
  // A header consistent with the node, as opening a store checks.
  formats::StoreHeader header;
  header.particle_count = p.size();
  header.total_mass = rec.mass;
  header.root_lo = rec.lo;
  header.root_hi = rec.hi;
  header.data_lo = header.data_hi = {p.x[0], p.y[0], p.z[0]};
  for (std::size_t i = 0; i < p.size(); ++i) {
    const std::array<double, 3> x = {p.x[i], p.y[i], p.z[i]};
    for (int a = 0; a < 3; ++a) {
      header.data_lo[a] = std::min(header.data_lo[a], x[a]);
      header.data_hi[a] = std::max(header.data_hi[a], x[a]);
    }
  }
  w.finish(header, {rec});
}

void expect_round_trip(const formats::ParticleBatch& in, const formats::ParticleBatch& out,
                       const NodeRecord& rec) {
  ASSERT_EQ(out.size(), in.size());
  // Positions: quantised to k-bit steps (max - min)/(2^k - 1) -> error <= half a step, plus the
  // rounding of min + q*step (2 ulp of the coordinate); and <= 1e-3 h whenever Q32 was chosen.
  const std::vector<double>* a_in[3] = {&in.x, &in.y, &in.z};
  const std::vector<double>* a_out[3] = {&out.x, &out.y, &out.z};
  for (int a = 0; a < 3; ++a) {
    const bool q = rec.columns[0].encoding == formats::ColumnEncoding::Q32;
    const double step =
        q ? (rec.ranges[a].max - rec.ranges[a].min) / (std::ldexp(1.0, rec.columns[0].bits) - 1)
          : 0.0;
    for (std::size_t i = 0; i < in.size(); ++i) {
      const double x = (*a_in[a])[i];
      const double err = std::fabs((*a_out[a])[i] - x);
      ASSERT_LE(err, 0.5 * step + 2 * std::nextafter(std::fabs(x), INFINITY) - 2 * std::fabs(x))
          << "axis " << a << " particle " << i;
      if (rec.columns[0].encoding == formats::ColumnEncoding::Q32) {
        ASSERT_LE(err,
                  1e-3 * in.h[i] + 2 * (std::nextafter(std::fabs(x), INFINITY) - std::fabs(x)));
      }
    }
  }
  // Scalars: float32 rounds to nearest, relative error <= 2^-24; float64 frames are exact.
  auto scalars = [&](const std::vector<double>& a, const std::vector<double>& b, const char* n) {
    ASSERT_EQ(a.size(), b.size()) << n;
    for (std::size_t i = 0; i < a.size(); ++i)
      ASSERT_LE(std::fabs(a[i] - b[i]), std::ldexp(std::fabs(a[i]), -24)) << n << " " << i;
  };
  scalars(in.h, out.h, "h");
  scalars(in.mass, out.mass, "mass");
  scalars(in.density, out.density, "density");
  for (const auto& [name, col] : in.fields) scalars(col, out.fields.at(name), name.c_str());
}

TEST(StoreFormat, RoundTripOfEveryAttributeWithinStatedBounds) {
  test::ScratchDir dir;
  for (double offset : {0.0, 1e9}) {
    formats::ParticleBatch p = test::make_particles({.n = 5000, .seed = 3, .offset = offset});
    const std::string path = dir.file("one.store");
    write_single_node(path, p);
    formats::StoreReader r(path);
    ASSERT_EQ(r.nodes().size(), 1u);
    expect_round_trip(p, r.read_node(0), r.nodes()[0]);
    // 5000 particles spread over ~1 with h >= 4e-4: far fewer than 32 bits suffice.
    EXPECT_EQ(r.nodes()[0].columns[0].encoding, formats::ColumnEncoding::Q32);
    EXPECT_LT(r.nodes()[0].columns[0].bits, offset == 0.0 ? 24u : 33u);
    // Only the asked-for columns are decoded.
    const formats::ParticleBatch only = r.read_node(0, {"Masses"});
    EXPECT_TRUE(only.x.empty());
    EXPECT_EQ(only.mass.size(), p.size());
    EXPECT_TRUE(formats::verify_store(path).ok) << formats::verify_store(path).message;
  }
}

TEST(StoreFormat, ValuesOutsideFloat32AndTinyHKeepFloat64Exactly) {
  test::ScratchDir dir;
  formats::ParticleBatch p = test::make_particles({.n = 100, .seed = 5});
  p.fields["InternalEnergy"][3] = 1e300;  // overflows float32
  p.fields["Velocities.x"][4] = 1e-320;   // float32 would flush it to zero
  p.h[7] = 1e-14;  // quantisation error bound 1e-3 h not reachable: positions stored exactly
  p.fields["ParticleIDs"][9] = 16777217;  // 2^24 + 1: an integer float32 cannot hold
  write_single_node(dir.file("s"), p);
  formats::StoreReader r(dir.file("s"));
  const NodeRecord& rec = r.nodes()[0];
  EXPECT_EQ(rec.columns[0].encoding, formats::ColumnEncoding::F64);
  const formats::ParticleBatch out = r.read_node(0);
  EXPECT_EQ(out.x, p.x);
  EXPECT_EQ(out.fields.at("InternalEnergy"), p.fields.at("InternalEnergy"));
  EXPECT_EQ(out.fields.at("Velocities.x"), p.fields.at("Velocities.x"));
  EXPECT_EQ(out.fields.at("ParticleIDs"), p.fields.at("ParticleIDs"));
  EXPECT_EQ(rec.columns[r.column_index("ParticleIDs")].encoding, formats::ColumnEncoding::F64);
  expect_round_trip(p, out, rec);
}

std::vector<unsigned char> slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}
void spit(const std::string& path, const std::vector<unsigned char>& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
}

std::string open_error(const std::string& path) {
  try {
    formats::StoreReader r(path);
  } catch (const formats::InputError& e) {
    return e.what();
  }
  return "";
}

TEST(StoreFormat, RefusesTruncatedForeignAndUnknownVersion) {
  test::ScratchDir dir;
  const std::string path = dir.file("a.store");
  write_single_node(path, test::make_particles({.n = 300}));
  const auto good = slurp(path);

  auto bytes = good;
  bytes.resize(bytes.size() - 1);
  spit(dir.file("t"), bytes);
  EXPECT_NE(open_error(dir.file("t")).find("truncated"), std::string::npos)
      << open_error(dir.file("t"));
  bytes.resize(50);
  spit(dir.file("t"), bytes);
  EXPECT_NE(open_error(dir.file("t")).find("too short"), std::string::npos);

  bytes = good;
  bytes[8] = 2;  // version 2
  spit(dir.file("v"), bytes);
  EXPECT_NE(open_error(dir.file("v")).find("version 2 is not supported"), std::string::npos)
      << open_error(dir.file("v"));

  bytes = good;
  std::memcpy(bytes.data(), "\x89HDF\r\n\x1a\n", 8);
  spit(dir.file("f"), bytes);
  EXPECT_NE(open_error(dir.file("f")).find("not a sphstream LOD store"), std::string::npos);

  // A flipped byte in the preamble, the JSON header or the node table.
  const formats::Preamble pre = formats::StoreReader(path).preamble();
  for (std::uint64_t at : {std::uint64_t(20), pre.header_offset + 5, pre.table_offset + 9}) {
    bytes = good;
    bytes[at] ^= 0x40;
    spit(dir.file("c"), bytes);
    EXPECT_NE(open_error(dir.file("c")).find("checksum mismatch"), std::string::npos)
        << "offset " << at << ": " << open_error(dir.file("c"));
  }
  EXPECT_EQ(open_error(path), "");
}

TEST(StoreFormat, UnfinishedWriterLeavesNothing) {
  test::ScratchDir dir;
  {
    const formats::ParticleBatch p = test::make_particles({.n = 100});
    formats::StoreWriter w(dir.file("x.store"), formats::schema_for(p));
    NodeRecord rec;
    w.write_node(p, rec);
  }  // destroyed without finish(): an interrupted run
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
}

}  // namespace
}  // namespace sphstream
