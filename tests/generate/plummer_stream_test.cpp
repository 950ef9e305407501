// The out-of-core Plummer generator (generate/plummer_stream.h): pieces of the sample are the
// in-memory sample, the analytic smoothing lengths agree with the kNN ones they stand in for,
// and a stream written block by block over several files reads back as that sample.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numeric>
#include <string>
#include <vector>

#include "formats/snapshot_reader.h"
#include "formats/snapshot_writer.h"
#include "generate/plummer.h"
#include "generate/plummer_stream.h"
#include "generate/sph_density.h"

namespace sphstream::gen {
namespace {

namespace fs = std::filesystem;

TEST(PlummerStream, RangesAreTheInMemorySample) {
  PlummerOptions o;
  o.n = 5003;
  o.seed = 11;
  o.center = {1.0, 2.0, -3.0};
  o.compute_sph = false;
  const formats::ParticleBatch all = make_plummer(o);
  for (const std::uint64_t first : {std::uint64_t{0}, std::uint64_t{1}, std::uint64_t{2500}}) {
    const std::size_t count = std::min<std::uint64_t>(1234, o.n - first);
    const formats::ParticleBatch part = sample_plummer_range(o, first, count);
    ASSERT_EQ(part.size(), count);
    for (std::size_t j = 0; j < count; ++j) {
      ASSERT_EQ(part.x[j], all.x[first + j]) << first + j;
      ASSERT_EQ(part.y[j], all.y[first + j]) << first + j;
      ASSERT_EQ(part.z[j], all.z[first + j]) << first + j;
      ASSERT_EQ(part.mass[j], all.mass[first + j]);
      ASSERT_EQ(part.fields.at("InternalEnergy")[j], all.fields.at("InternalEnergy")[first + j]);
    }
  }
  EXPECT_THROW(sample_plummer_range(o, 5000, 4), std::invalid_argument);
}

double median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// Per radial shell, the median of h_kNN / h_analytic over the same particles against its
// prediction. For a Poisson sample the kNN ball volume is Gamma(k-1)-distributed about the mean
// (k-1)/n that the analytic h uses: median ratio (median Gamma(63) / 63)^(1/3) = 0.9982 at
// k = 64. The density's curvature across the ball of radius R = 2h adds particles, n V (1 +
// (lap n / n) R^2 / 10), so the kNN ball shrinks by (1 - (lap rho / rho) R^2 / 30), with
// lap rho / rho = (20 s^2 - 15) / (a^2 (1 + s^2)^2) for the Plummer profile (s = r/a): -2.4% at
// the centre, +2% at 2.6a for n = 6e4. What remains is O(R^4) and the shell's sampling scatter
// (4% per particle / sqrt(count) < 0.2%); the bound is 0.6%, three times that scatter.
TEST(PlummerStream, AnalyticSmoothingLengthsMatchKnnOnes) {
  PlummerOptions o;
  o.n = 60000;
  o.seed = 5;
  o.neighbours = 64;
  formats::ParticleBatch b = make_plummer(o);  // kNN h
  const std::vector<double> knn_h = b.h;
  fill_analytic_h_and_density(b, o);
  const double edges[] = {0.0, 0.3, 0.6, 1.0, 1.5, 2.2, 3.0};
  for (int s = 0; s + 1 < int(std::size(edges)); ++s) {
    std::vector<double> ratio;
    for (std::size_t i = 0; i < b.size(); ++i) {
      const double r = std::hypot(b.x[i], b.y[i], b.z[i]);
      if (r < edges[s] || r >= edges[s + 1]) continue;
      const double s2 = r * r / (o.scale * o.scale);
      const double laplacian = (20.0 * s2 - 15.0) / (o.scale * o.scale * (1 + s2) * (1 + s2));
      const double support = 2.0 * b.h[i];
      const double predicted = 0.9982 * (1.0 - laplacian * support * support / 30.0);
      ratio.push_back(knn_h[i] / b.h[i] / predicted);
    }
    ASSERT_GT(ratio.size(), 1000u) << "shell " << s;
    EXPECT_NEAR(median(ratio), 1.0, 0.006) << "shell [" << edges[s] << ", " << edges[s + 1] << ")";
  }
  // The density is the sampled one, rho(r) / f_t, exactly.
  const double ft = plummer_truncated_fraction(o.truncation);
  for (std::size_t i = 0; i < b.size(); i += 997) {
    const double r = std::hypot(b.x[i], b.y[i], b.z[i]);
    EXPECT_DOUBLE_EQ(b.density[i], plummer_density(o.mass, o.scale, r) / ft);
  }
}

TEST(PlummerStream, BlocksOverSeveralFilesReadBackAsTheSample) {
  const fs::path dir =
      fs::temp_directory_path() / ("sphstream_plummer_stream_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  PlummerOptions o;
  o.n = 10007;
  o.seed = 2;
  o.mass = 3.0;
  formats::SnapshotWriteOptions base;
  base.files = 3;
  base.double_precision = true;
  const std::string path = (dir / "big.hdf5").string();
  auto writer = formats::open_snapshot_writer(path, plummer_stream_write_options(o, base));
  PlummerStreamOptions s;
  s.block = 1000;  // blocks straddle the file boundaries (3336, 3336, 3335 particles)
  std::vector<std::uint64_t> seen;
  s.progress = [&](std::uint64_t written) { seen.push_back(written); };
  stream_plummer(o, *writer, s);
  writer->close();
  ASSERT_EQ(seen.size(), 11u);
  EXPECT_EQ(seen.back(), o.n);

  formats::ReadOptions ro;
  ro.fields = {"InternalEnergy"};
  const formats::ParticleBatch b = formats::read_snapshot(writer->paths(), ro);
  o.compute_sph = false;
  formats::ParticleBatch want = make_plummer(o);
  fill_analytic_h_and_density(want, o);
  ASSERT_EQ(b.size(), want.size());
  for (std::size_t i = 0; i < b.size(); ++i) {
    ASSERT_EQ(b.x[i], want.x[i]) << i;
    ASSERT_EQ(b.z[i], want.z[i]) << i;
    ASSERT_EQ(b.h[i], want.h[i]) << i;  // float64 file: H = 2h and back are exact
    ASSERT_EQ(b.density[i], want.density[i]) << i;
    ASSERT_EQ(b.fields.at("InternalEnergy")[i], want.fields.at("InternalEnergy")[i]) << i;
  }
  EXPECT_NEAR(std::accumulate(b.mass.begin(), b.mass.end(), 0.0), o.mass, 1e-12);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace sphstream::gen
