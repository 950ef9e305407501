// End-to-end: generate → render (multi-file input, both backends agree), generate → preprocess →
// info → verify, and a flipped payload byte caught by verify with the node named.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "integration/cli_fixture.h"
#include "runtime/core/image.h"

namespace sphstream::test {
namespace {

namespace fs = std::filesystem;

TEST(Pipeline, MultiFileSnapshotRendersLikeOneFile) {
  TempDir dir;
  const std::string one = dir.file("one.hdf5"), parts = dir.file("parts.hdf5");
  ASSERT_EQ(run_sphstream("generate plummer --n 20000 --seed 3 -o '" + one + "'").exit_code, 0);
  ASSERT_EQ(
      run_sphstream("generate plummer --n 20000 --seed 3 --files 3 -o '" + parts + "'").exit_code,
      0);
  const std::string cam =
      " --mode column --width 96 --height 96 --eye 0,0,6 --look-at 0,0,0 --fov 40 ";
  const auto a = run_sphstream("render '" + one + "'" + cam + "--raw '" + dir.file("a.npy") + "'");
  ASSERT_EQ(a.exit_code, 0) << a.err;
  // All parts given explicitly, and part 0 alone (its siblings are found).
  const std::string p0 = dir.file("parts.0.hdf5"), p1 = dir.file("parts.1.hdf5"),
                    p2 = dir.file("parts.2.hdf5");
  const auto b = run_sphstream("render '" + p0 + "' '" + p1 + "' '" + p2 + "'" + cam + "--raw '" +
                               dir.file("b.npy") + "'");
  ASSERT_EQ(b.exit_code, 0) << b.err;
  const auto c = run_sphstream("render '" + p0 + "'" + cam + "--raw '" + dir.file("c.npy") + "'");
  ASSERT_EQ(c.exit_code, 0) << c.err;
  const auto ia = runtime::read_npy(dir.file("a.npy")), ib = runtime::read_npy(dir.file("b.npy")),
             ic = runtime::read_npy(dir.file("c.npy"));
  // Same particles in the same order: the images are identical, not merely close.
  EXPECT_EQ(ia.pixels, ib.pixels);
  EXPECT_EQ(ia.pixels, ic.pixels);
}

TEST(Pipeline, GlAgreesWithReferenceOnStiffScene) {
  // Two clusters whose h differ by ~2e3, offset by 1e9: rendering camera-relative in double keeps
  // the dense cluster intact; GL (float, camera-relative) and the double reference agree.
  TempDir dir;
  const std::string snap = dir.file("stiff.hdf5");
  ASSERT_EQ(run_sphstream("generate stiff --n 20000 -o '" + snap + "'").exit_code, 0);
  const std::string cam =
      " --mode column --width 128 --height 128 --eye 1000000001,1000000000,1000000008"
      " --look-at 1000000001,1000000000,1000000000 --fov 30 --splat-max-radius 0 ";
  const auto g = run_sphstream("render '" + snap + "'" + cam + "--raw '" + dir.file("g.npy") + "'");
  ASSERT_EQ(g.exit_code, 0) << g.err;
  const auto r = run_sphstream("render '" + snap + "'" + cam + "--backend reference --raw '" +
                               dir.file("r.npy") + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // Float accumulation of up to ~1e3 overlapping splats per pixel and the float line-integral
  // table (linear interpolation, 4096 samples: ~1e-7 of f(0)) bound the difference near 1e-5;
  // 1e-3 would still catch a lost cluster (its mass is 1 % of the total, concentrated).
  EXPECT_LT(runtime::relative_l2(runtime::read_npy(dir.file("g.npy")),
                                 runtime::read_npy(dir.file("r.npy"))),
            1e-3);
}

TEST(Pipeline, PreprocessInfoVerifyAndCorruption) {
  TempDir dir;
  const std::string snap = dir.file("p.hdf5"), store = dir.file("p.sphstore");
  ASSERT_EQ(run_sphstream("generate plummer --n 30000 -o '" + snap + "'").exit_code, 0);
  const auto pre = run_sphstream("preprocess '" + snap + "' -o '" + store + "' --memory 64M");
  ASSERT_EQ(pre.exit_code, 0) << pre.err;
  ASSERT_TRUE(fs::exists(store));
  const auto info = run_sphstream("info '" + store + "'");
  ASSERT_EQ(info.exit_code, 0) << info.err;
  EXPECT_NE(info.out.find("30000"), std::string::npos) << info.out;
  ASSERT_EQ(run_sphstream("verify '" + store + "'").exit_code, 0);

  // Flip one byte in the middle of the payload (the payload follows the 96-byte preamble).
  {
    std::fstream f(store, std::ios::in | std::ios::out | std::ios::binary);
    f.seekg(4096);
    char byte = 0;
    f.read(&byte, 1);
    byte ^= 0x5a;
    f.seekp(4096);
    f.write(&byte, 1);
  }
  const auto bad = run_sphstream("verify '" + store + "'");
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE((bad.out + bad.err).find("node"), std::string::npos) << bad.out << bad.err;
}

// A budget the program meets with room to spare: 32 MiB, or under ASan (the sanitizer suite),
// whose runtime and shadow memory alone hold 45 MiB before preprocessing starts, 96 MiB.
#ifdef SPHSTREAM_SANITIZED
constexpr const char* kSmallBudget = "96M";
#else
constexpr const char* kSmallBudget = "32M";
#endif

// The out-of-core path end to end: a streamed multi-file snapshot (analytic h), a glob as the
// preprocess input, and the store holds every particle and verifies.
TEST(Pipeline, StreamedMultiFileGenerateThroughPreprocess) {
  TempDir dir;
  const auto gen = run_sphstream("generate plummer --n 50000 --smoothing analytic --files 3 -o '" +
                                 dir.file("s.hdf5") + "'");
  ASSERT_EQ(gen.exit_code, 0) << gen.err;
  EXPECT_NE(gen.out.find("streamed"), std::string::npos) << gen.out;
  for (const char* part : {"s.0.hdf5", "s.1.hdf5", "s.2.hdf5"})
    ASSERT_TRUE(fs::exists(dir.file(part))) << part;
  const std::string store = dir.file("s.sphstore");
  const auto pre = run_sphstream("preprocess '" + dir.file("s.*.hdf5") + "' -o '" + store +
                                 "' --memory " + kSmallBudget);
  ASSERT_EQ(pre.exit_code, 0) << pre.err;
  const auto info = run_sphstream("info '" + store + "'");
  ASSERT_EQ(info.exit_code, 0) << info.err;
  EXPECT_NE(info.out.find("50000"), std::string::npos) << info.out;
  EXPECT_EQ(run_sphstream("verify '" + store + "'").exit_code, 0);
}

}  // namespace
}  // namespace sphstream::test
