// Rendering from a LOD store (`sphstream render STORE --quality λ`): the cut at λ → 0 is the
// in-core render of the same particles, a coarse cut conserves the mass in view, culled nodes
// never leave the disk, and a corrupt payload is refused (or skipped on request) with the node
// named.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <numeric>

#include <nlohmann/json.hpp>

#include "integration/cli_fixture.h"
#include "runtime/core/image.h"

namespace sphstream::test {
namespace {

namespace fs = std::filesystem;

const char* kCamera =
    " --mode column --width 128 --height 128 --eye 0,0,12 --look-at 0,0,0 --fov 50 ";

class StoreRender : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir;
    const std::string snap = dir_->file("p.hdf5");
    ASSERT_EQ(run_sphstream("generate plummer --n 40000 --truncate 5 -o '" + snap + "'").exit_code,
              0);
    ASSERT_EQ(run_sphstream("preprocess '" + snap + "' -o '" + dir_->file("lossless.store") +
                            "' --lossless --leaf-capacity 1024")
                  .exit_code,
              0);
    ASSERT_EQ(run_sphstream("preprocess '" + snap + "' -o '" + dir_->file("q.store") +
                            "' --leaf-capacity 1024")
                  .exit_code,
              0);
    const auto r =
        run_sphstream("render '" + snap + "'" + kCamera + "--raw '" + dir_->file("core.npy") + "'");
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  static void TearDownTestSuite() { delete dir_; }

  // Renders `store` at quality λ; returns the image and the stats' "lod" object.
  static runtime::Image render(const std::string& store, double lambda, nlohmann::json* lod,
                               const std::string& camera = kCamera) {
    const std::string npy = dir_->file("out.npy"), js = dir_->file("out.json");
    const auto r =
        run_sphstream("render '" + dir_->file(store) + "'" + camera + "--quality " +
                      std::to_string(lambda) + " --raw '" + npy + "' --stats '" + js + "'");
    EXPECT_EQ(r.exit_code, 0) << r.err;
    if (lod) *lod = nlohmann::json::parse(std::ifstream(js))["lod"];
    return runtime::read_npy(npy);
  }
  static double sum(const runtime::Image& i) {
    return std::accumulate(i.pixels.begin(), i.pixels.end(), 0.0);
  }
  static TempDir* dir_;
};
TempDir* StoreRender::dir_ = nullptr;

TEST_F(StoreRender, FullDetailEqualsInCoreRender) {
  const runtime::Image core = runtime::read_npy(dir_->file("core.npy"));
  nlohmann::json lod;
  const runtime::Image lossless = render("lossless.store", 0.0, &lod);
  EXPECT_EQ(lod["particles_selected"].get<int>(), 40000);
  EXPECT_EQ(lod["nodes_selected"], lod["leaves_selected"]);
  // Same particles, summed in another order in float: ~1e-7 per pixel (measured 6e-7 in L2).
  EXPECT_LT(runtime::relative_l2(lossless, core), 1e-5);
  // Quantised positions move each particle by <= 1e-3 h, changing its kernel by <= 1e-3 h |∇W|,
  // about 2e-3 of its peak; averaged over the many particles of a pixel (measured 4e-5).
  EXPECT_LT(runtime::relative_l2(render("q.store", 0.0, nullptr), core), 1e-3);
}

TEST_F(StoreRender, CoarseCutConservesMassAndReadsLess) {
  const runtime::Image core = runtime::read_npy(dir_->file("core.npy"));
  nlohmann::json lod;
  const runtime::Image coarse = render("q.store", 8.0, &lod);
  EXPECT_LT(lod["particles_selected"].get<int>(), 40000);
  EXPECT_LT(lod["leaves_selected"].get<int>(), lod["nodes_selected"].get<int>());
  // Representatives conserve mass and the renderers conserve the mass of every kernel, so the
  // image integral stays (mass in view: everything); only its distribution coarsens.
  EXPECT_NEAR(sum(coarse) / sum(core), 1.0, 1e-4);
  EXPECT_LT(runtime::relative_l2(coarse, core), 0.1);
}

TEST_F(StoreRender, NodesOutsideTheFrustumStayOnDisk) {
  nlohmann::json lod;
  const runtime::Image away =
      render("q.store", 1.0, &lod,
             " --mode column --width 128 --height 128 --eye 0,0,12 --look-at 0,0,24 --fov 50 ");
  EXPECT_EQ(lod["nodes_selected"].get<int>(), 0);
  EXPECT_GT(lod["nodes_culled"].get<int>(), 0);
  EXPECT_EQ(sum(away), 0.0);
}

TEST_F(StoreRender, CorruptPayloadIsRefusedOrSkipped) {
  const std::string bad = dir_->file("bad.store");
  fs::copy_file(dir_->file("q.store"), bad, fs::copy_options::overwrite_existing);
  {
    std::fstream f(bad, std::ios::in | std::ios::out | std::ios::binary);
    f.seekg(2000);  // inside the payload, which follows the 96-byte preamble
    char byte = 0;
    f.read(&byte, 1);
    byte ^= 0x21;
    f.seekp(2000);
    f.write(&byte, 1);
  }
  const std::string out = dir_->file("bad.npy");
  const auto refused =
      run_sphstream("render '" + bad + "'" + kCamera + "--quality 0 --raw '" + out + "'");
  EXPECT_NE(refused.exit_code, 0);
  EXPECT_NE(refused.err.find("node"), std::string::npos) << refused.err;
  EXPECT_FALSE(fs::exists(out));
  const auto skipped = run_sphstream("render '" + bad + "'" + kCamera +
                                     "--quality 0 --skip-bad-nodes --raw '" + out + "'");
  EXPECT_EQ(skipped.exit_code, 0) << skipped.err;
  EXPECT_NE(skipped.err.find("rendered without it"), std::string::npos) << skipped.err;
  EXPECT_TRUE(fs::exists(out));
}

TEST_F(StoreRender, FieldNotKeptIsNamedWithTheFix) {
  const auto r = run_sphstream("render '" + dir_->file("q.store") + "'" + kCamera +
                               "--field InternalEnergy --raw '" + dir_->file("f.npy") + "'");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("InternalEnergy: not in this store (`preprocess --fields InternalEnergy`"),
            std::string::npos)
      << r.err;
}

// --memory: a cut that needs more than the budget is rendered at the finest quality that fits
// (fit_lod_quality: bisection to 1% in λ), says so on stderr and in the stats, and conserves
// the mass in view like any cut.
TEST_F(StoreRender, MemoryBudgetCoarsensTheCut) {
  nlohmann::json fine;
  const runtime::Image full = render("q.store", 0.5, &fine);
  const int fine_count = fine["particles_selected"].get<int>();
  // 160 bytes per particle (kRenderBytesPerParticle): room for about a quarter of the fine cut.
  const std::uint64_t budget = std::uint64_t(fine_count / 4) * 160;
  const std::string camera = std::string(kCamera) + "--memory " + std::to_string(budget) + " ";
  const std::string npy = dir_->file("budget.npy"), js = dir_->file("budget.json");
  const auto r = run_sphstream("render '" + dir_->file("q.store") + "'" + camera +
                               "--quality 0.5 --raw '" + npy + "' --stats '" + js + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("rendering at --quality"), std::string::npos) << r.err;
  const nlohmann::json lod = nlohmann::json::parse(std::ifstream(js))["lod"];
  const double lambda = lod["quality"].get<double>();
  EXPECT_GT(lambda, 0.5);
  EXPECT_EQ(lod["quality_asked"].get<double>(), 0.5);
  EXPECT_LE(lod["particles_selected"].get<int>(), fine_count / 4);
  // The finest that fits: 1% finer no longer does (bisection resolution).
  nlohmann::json finer;
  render("q.store", lambda / 1.011, &finer);
  EXPECT_GT(finer["particles_selected"].get<int>(), fine_count / 4);
  // Mass in view: the image integral of the coarse cut is the fine one's (measured 1e-4 for λ=8).
  EXPECT_NEAR(sum(runtime::read_npy(npy)) / sum(full), 1.0, 1e-3);
}

}  // namespace
}  // namespace sphstream::test

namespace sphstream::test {
namespace {

// The GADGET cosmological box (tests/data): its BoxSize reaches the store, and a full-detail
// render from the store wraps and clips like the in-core render of the snapshot.
TEST(PeriodicStore, CosmologicalBoxRendersLikeTheSnapshot) {
  const std::string snap = std::string(SPHSTREAM_SHARED_DATA) + "/gadget2-lcdm-gas-z0.hdf5";
  TempDir dir;
  const std::string store = dir.file("box.store");
  ASSERT_EQ(run_sphstream("preprocess '" + snap + "' -o '" + store + "'").exit_code, 0);
  const auto info = run_sphstream("info '" + store + "'");
  EXPECT_NE(info.out.find("periodic box side 50000"), std::string::npos) << info.out;
  const std::string cam =
      " --width 96 --height 96 --eye 60000,70000,90000 --look-at 25000,25000,25000 "
      "--fov 40 --stats '" +
      dir.file("s.json") + "' --raw ";
  ASSERT_EQ(run_sphstream("render '" + snap + "'" + cam + "'" + dir.file("a.npy") + "'").exit_code,
            0);
  const nlohmann::json periodic =
      nlohmann::json::parse(std::ifstream(dir.file("s.json")))["periodic"];
  ASSERT_FALSE(periodic.is_null());
  EXPECT_GT(periodic["images"].get<int>(), 0);
  ASSERT_EQ(
      run_sphstream("render '" + store + "' --quality 0" + cam + "'" + dir.file("b.npy") + "'")
          .exit_code,
      0);
  // Quantised store positions (<= 1e-3 h): as FullDetailEqualsInCoreRender.
  EXPECT_LT(runtime::relative_l2(runtime::read_npy(dir.file("b.npy")),
                                 runtime::read_npy(dir.file("a.npy"))),
            1e-3);
  // A narrow view of the face x = 0: the particles near x = L are outside the frustum, their
  // images inside it, so the cut must keep their nodes (lod_cut tests a node's images too;
  // without that the store's image is 6% off here).
  const std::string face =
      " --width 64 --height 64 --eye 3000,25000,90000 --look-at 3000,25000,25000 --fov 10 --raw ";
  auto render = [&](const std::string& input, const std::string& npy) {
    return run_sphstream("render '" + input + "'" + face + "'" + dir.file(npy) + "'").exit_code;
  };
  ASSERT_EQ(render(snap, "fa.npy"), 0);
  ASSERT_EQ(render(store + "' --quality '0", "fb.npy"), 0);
  EXPECT_LT(runtime::relative_l2(runtime::read_npy(dir.file("fb.npy")),
                                 runtime::read_npy(dir.file("fa.npy"))),
            1e-3);
  // --periodic tile from inside the box: copies fill the view; the store's per-copy cuts give
  // the snapshot's image.
  const std::string inside =
      " --periodic tile --width 64 --height 64 --eye 25000,25000,25000 --look-at 0,25000,25000 "
      "--fov 70 --raw ";
  ASSERT_EQ(
      run_sphstream("render '" + snap + "'" + inside + "'" + dir.file("ta.npy") + "'").exit_code,
      0);
  ASSERT_EQ(
      run_sphstream("render '" + store + "' --quality 0" + inside + "'" + dir.file("tb.npy") + "'")
          .exit_code,
      0);
  const runtime::Image tiled = runtime::read_npy(dir.file("ta.npy"));
  EXPECT_LT(runtime::relative_l2(runtime::read_npy(dir.file("tb.npy")), tiled), 1e-3);
  EXPECT_GT(*std::min_element(tiled.pixels.begin(), tiled.pixels.end()), 0.0f);  // no edges
  // The same frame through fly --stand-ins, every node resident, at a quality where near and far
  // copies get cuts at different levels: each copy must be served its own cut (serving one
  // copy's nodes to another would count their regions twice).
  std::ofstream(dir.file("centre.json"))
      << R"({"keyframes": [{"time": 0, "eye": [25000, 25000, 25000], "look_at": [0, 25000, 25000],
             "fov": 70}]})";
  ASSERT_EQ(
      run_sphstream("render '" + store + "' --quality 4" + inside + "'" + dir.file("tq.npy") + "'")
          .exit_code,
      0);
  ASSERT_EQ(run_sphstream("fly '" + store +
                          "' --periodic tile --quality 4 --stand-ins --width 64 "
                          "--height 64 --frames 1 --path '" +
                          dir.file("centre.json") + "' --raw '" + dir.file("tc%d.npy") + "'")
                .exit_code,
            0);
  EXPECT_LT(runtime::relative_l2(runtime::read_npy(dir.file("tc0.npy")),
                                 runtime::read_npy(dir.file("tq.npy"))),
            1e-6);
  ASSERT_EQ(
      run_sphstream("render '" + snap + "' --periodic off" + cam + "'" + dir.file("c.npy") + "'")
          .exit_code,
      0);
  EXPECT_TRUE(nlohmann::json::parse(std::ifstream(dir.file("s.json")))["periodic"].is_null());
}

}  // namespace
}  // namespace sphstream::test
