// The frame pipeline's sources and frames (runtime/stream), directly rather than through the
// program: a store frame is its LOD cut (node for node, particle for particle), fitted to the
// frame's memory budget; a frame from resident nodes only covers the cut with stand-ins while the
// loads run, then is the cut itself; a snapshot frame is all of it, plus its periodic images when
// it has a box, and so is one of particles handed over in memory; tiling gives every box copy
// in view its own cut and shift; and prepare_frame honours --near/--far and refuses a near plane
// behind the far one.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include "formats/snapshot_writer.h"
#include "preprocess/particles_fixture.h"
#include "preprocess/store_build_fixture.h"
#include "runtime/core/lod_cut.h"
#include "runtime/stream/frame_pipeline.h"
#include "runtime/stream/frame_source.h"
#include "runtime/stream/look.h"

namespace sphstream::runtime {
namespace {

const std::string kBox = std::string(SPHSTREAM_SHARED_DATA) + "/gadget2-lcdm-gas-z0.hdf5";

double mass_of(const SourceFrame& f) {
  double m = 0.0;
  for (const auto& b : f.batches) m += std::accumulate(b->mass.begin(), b->mass.end(), 0.0);
  return m;
}

class StoreSource : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::ScratchDir;
    preprocess::PreprocessConfig cfg;
    cfg.tree.leaf_capacity = 256;
    test::build_from_batch(test::make_particles({.n = 30000, .seed = 5}), store(), cfg);
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::string store() { return dir_->file("s.store"); }

  // A camera 2.5 data sizes away, seeing part of the data (some nodes culled).
  static ViewTransform view(const formats::StoreReader& s) {
    const auto& h = s.header();
    const glm::dvec3 lo(h.data_lo[0], h.data_lo[1], h.data_lo[2]);
    const glm::dvec3 hi(h.data_hi[0], h.data_hi[1], h.data_hi[2]);
    Camera cam;
    cam.look_at = 0.5 * (lo + hi);
    cam.eye = cam.look_at + glm::length(hi - lo) * glm::dvec3(0.6, 0.5, 1.2);
    cam.fov_y_deg = 30;
    cam.width = cam.height = 256;
    return ViewTransform(cam);
  }

  static test::ScratchDir* dir_;
};
test::ScratchDir* StoreSource::dir_ = nullptr;

SourceOptions store_options(std::uint64_t frame_bytes = 1ull << 30) {
  SourceOptions o;
  o.frame_bytes = frame_bytes;
  o.cache_bytes = 256 << 20;
  o.resident_bytes = 1 << 20;
  return o;
}

TEST_F(StoreSource, ExactFrameIsTheCutAtTheQualityAsked) {
  const formats::StoreReader reader(store());
  const ViewTransform v = view(reader);
  const std::vector<std::uint32_t> cut = lod_cut(reader.nodes(), v, 1.0);
  FrameSource source({store()}, store_options());
  ASSERT_TRUE(source.is_store());
  const SourceFrame f = source.acquire(v, Fidelity::Exact);
  ASSERT_TRUE(f.lod.has_value());
  EXPECT_EQ(f.quality, 1.0);
  EXPECT_EQ(f.lod->nodes_selected, cut.size());
  EXPECT_EQ(f.lod->nodes_served, cut.size());
  EXPECT_EQ(f.batches.size(), cut.size());
  std::uint64_t in_cut = 0;
  for (std::uint32_t n : cut) in_cut += reader.nodes()[n].count;
  EXPECT_EQ(f.particles, in_cut);
  EXPECT_EQ(f.lod->particles_selected, in_cut);
  EXPECT_EQ(f.lod->loaded, cut.size());  // a cold cache: every node read for this frame
  EXPECT_GT(cut.size(), 10u);
  // The next frame of the same view is served from the cache.
  const SourceFrame again = source.acquire(v, Fidelity::Exact);
  EXPECT_EQ(again.lod->hits, cut.size());
  EXPECT_EQ(again.lod->loaded, 0u);
  EXPECT_EQ(source.pager_stats()->nodes_read, cut.size());
}

// A budget of a quarter of the full cut's particles (kRenderBytesPerParticle each) raises λ (a
// coarser cut) until the cut fits.
TEST_F(StoreSource, FrameBudgetCoarsensTheCut) {
  const formats::StoreReader reader(store());
  const ViewTransform v = view(reader);
  std::uint64_t full = 0;
  for (std::uint32_t n : lod_cut(reader.nodes(), v, 1.0)) full += reader.nodes()[n].count;
  FrameSource source({store()}, store_options(full / 4 * kRenderBytesPerParticle));
  const SourceFrame f = source.acquire(v, Fidelity::Exact);
  EXPECT_GT(f.quality, 1.0);
  EXPECT_EQ(f.lod->quality, f.quality);
  EXPECT_EQ(f.lod->quality_asked, 1.0);
  EXPECT_LE(f.particles, full / 4);
  EXPECT_GT(f.particles, full / 16);  // not coarsened further than needed
}

// A coarse cut's representatives average their originals' densities away (m/ρ adds up), yet the
// frame's fitted transfer-function range spans the originals' values (SourceFrame's
// coarse_value_min/max: the leaves' ranges under its coarse nodes), so that a coarse frame is
// coloured as the exact one; the exact cut has no coarse nodes and its particles' range alone.
TEST_F(StoreSource, CoarseFrameSpansTheOriginalsValues) {
  const formats::ParticleBatch input = test::make_particles({.n = 30000, .seed = 5});
  const auto [lo, hi] = std::minmax_element(input.density.begin(), input.density.end());
  const formats::StoreReader reader(store());
  ViewTransform v = view(reader);
  Camera cam = v.camera();
  cam.eye = cam.look_at + 2.0 * (cam.eye - cam.look_at);  // all of the data in view
  cam.fov_y_deg = 60;
  v = ViewTransform(cam);
  RenderSettings s;
  s.mode = RenderMode::Dvr;
  s.log_scale = true;
  const FrameRequest request{v, s, 0.0, 0.0, "s"};
  FrameSource source({store()}, store_options());
  source.set_quality(0.0);
  const SourceFrame exact = source.acquire(v, Fidelity::Exact);
  EXPECT_TRUE(std::isnan(exact.coarse_value_min) && std::isnan(exact.coarse_value_max));
  // The store holds densities in float32; its records' ranges are of the values before
  // encoding (STORE_FORMAT.md): equal to float rounding, 6e-8.
  const double f32 = 6e-8 * *hi;
  const PreparedFrame e = prepare_frame(request, exact, false, false);
  EXPECT_NEAR(e.settings.range_max, *hi, f32);  // every original in view
  source.set_quality(1e6);                      // the coarsest cut: the root's representatives
  const SourceFrame coarse = source.acquire(v, Fidelity::Exact);
  ASSERT_EQ(coarse.lod->nodes_selected, 1u);
  EXPECT_EQ(coarse.coarse_value_min, *lo);
  EXPECT_EQ(coarse.coarse_value_max, *hi);
  double reps_max = 0.0;
  for (const auto& b : coarse.batches)
    for (double d : b->density) reps_max = std::max(reps_max, d);
  EXPECT_LT(reps_max, 0.9 * *hi);  // the representatives alone would fit another range
  const PreparedFrame c = prepare_frame(request, coarse, false, false);
  EXPECT_NEAR(c.settings.range_max, e.settings.range_max, f32);
  EXPECT_NEAR(c.settings.range_min, e.settings.range_min, f32);
}

// From resident nodes only, a cold frame is covered by stand-ins (the pinned top levels), its mass
// conserved; once the loads have landed, the same request is the cut itself.
TEST_F(StoreSource, AvailableFrameStandsInUntilTheLoadsLand) {
  const formats::StoreReader reader(store());
  const ViewTransform v = view(reader);
  FrameSource source({store()}, store_options());
  const SourceFrame exact = FrameSource({store()}, store_options()).acquire(v, Fidelity::Exact);
  const SourceFrame cold = source.acquire(v, Fidelity::Available);
  EXPECT_GT(cold.lod->missing, 0u);
  EXPECT_GT(cold.lod->stand_ins, 0u);
  // Stand-ins carry their subtree's mass, summed in float32 (the pager test's bound).
  EXPECT_NEAR(mass_of(cold), mass_of(exact), 1e-6 * mass_of(exact));
  source.wait_idle();
  const SourceFrame warm = source.acquire(v, Fidelity::Available);
  EXPECT_EQ(warm.lod->missing, 0u);
  EXPECT_EQ(warm.lod->stand_ins, 0u);
  EXPECT_EQ(warm.particles, exact.particles);
}

// The cosmological box: every particle, plus the periodic images of those near a face.
TEST(SnapshotSource, FrameIsTheSnapshotWithItsPeriodicImages) {
  FrameSource source({kBox}, SourceOptions{});
  ASSERT_FALSE(source.is_store());
  ASSERT_TRUE(source.periodic_box().enabled());
  Camera cam;
  cam.width = cam.height = 64;
  const double L = source.periodic_box().size;
  cam.eye = source.periodic_box().lo + glm::dvec3(0.5 * L, 0.5 * L, 3.0 * L);
  cam.look_at = source.periodic_box().lo + glm::dvec3(0.5 * L);
  const SourceFrame f = source.acquire(ViewTransform(cam), Fidelity::Exact);
  EXPECT_FALSE(f.lod.has_value());
  EXPECT_EQ(f.particles, source.info().count);
  EXPECT_EQ(f.batches.size(), 2u);
  EXPECT_EQ(f.periodic_images, f.batches[1]->size());
  EXPECT_GT(f.periodic_images, 0u);
}

// Tiling: each box copy in view is one shift of the whole box, a multiple of its size.
TEST(SnapshotSource, TilingGivesEveryCopyInViewItsShift) {
  SourceOptions o;
  o.tile = true;
  FrameSource source({kBox}, o);
  const PeriodicBox& box = source.periodic_box();
  const double L = box.size;
  Camera cam;
  cam.eye = box.lo + glm::dvec3(0.5 * L, 0.5 * L, 0.5 * L);  // inside: copies all around
  cam.look_at = cam.eye + glm::dvec3(0.0, 0.0, -1.0);
  cam.fov_y_deg = 60;
  cam.width = cam.height = 64;
  const SourceFrame f = source.acquire(ViewTransform(cam), Fidelity::Exact);
  ASSERT_GT(f.box_copies, 1u);
  ASSERT_EQ(f.shifts.size(), f.batches.size());
  EXPECT_EQ(f.particles, source.info().count * f.box_copies);
  for (const glm::dvec3& s : f.shifts)
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(s[a] / L, std::round(s[a] / L), 1e-12);
}

TEST(SnapshotSource, TilingNeedsABox) {
  SourceOptions o;
  o.tile = true;
  const std::string sedov = std::string(SPHSTREAM_SHARED_DATA) + "/phantom-sedov-t0.1.gadget";
  EXPECT_THROW(FrameSource({sedov}, o), std::invalid_argument);
}

// Particles handed over in memory (the Python module's arrays) with the file's BoxSize: the same
// box, the same periodic images, the same frame as the file's.
TEST(SnapshotSource, ParticlesInMemoryAreServedAsTheirFile) {
  FrameSource file({kBox}, SourceOptions{});
  formats::SnapshotInfo info;
  formats::ParticleBatch batch = formats::read_snapshot({kBox}, {}, &info);
  FrameSource memory(std::make_shared<const formats::ParticleBatch>(std::move(batch)), info,
                     SourceOptions{});
  ASSERT_TRUE(memory.periodic_box().enabled());
  EXPECT_EQ(memory.periodic_box().lo, file.periodic_box().lo);
  EXPECT_EQ(memory.periodic_box().size, file.periodic_box().size);
  Camera cam;
  cam.width = cam.height = 64;
  cam.eye = file.periodic_box().lo + glm::dvec3(0.5, 0.5, 3.0) * file.periodic_box().size;
  cam.look_at = file.periodic_box().lo + glm::dvec3(0.5 * file.periodic_box().size);
  const SourceFrame a = memory.acquire(ViewTransform(cam), Fidelity::Exact);
  const SourceFrame b = file.acquire(ViewTransform(cam), Fidelity::Exact);
  ASSERT_EQ(a.batches.size(), 2u);
  ASSERT_EQ(b.batches.size(), 2u);
  EXPECT_EQ(a.periodic_images, b.periodic_images);
  EXPECT_EQ(a.batches[1]->x, b.batches[1]->x);  // the images, particle for particle
  EXPECT_EQ(mass_of(a), mass_of(b));
  // Tiling from memory needs the box as from a file.
  SourceOptions tile;
  tile.tile = true;
  info.box_size = 0.0;
  EXPECT_THROW(FrameSource(a.batches[0], info, tile), std::invalid_argument);
}

// A snapshot whose files allow it is read where it lies for column frames of the density
// (SourceOptions::map): its frames carry the mapped columns instead of a batch, and the cpu
// renderer draws them to the image of the read snapshot bit for bit (the same values, read in
// the same order). A periodic box to wrap into, or the volume modes' density, read as before.
// A snapshot written as `name` renders the same image mapped as read.
void expect_mapped_image_as_read(const std::string& name) {
  test::ScratchDir dir;
  const std::string path = dir.file(name);
  formats::write_snapshot(path, test::make_particles({.n = 20000, .seed = 9}), {});
  SourceOptions read, mapped;
  read.density = mapped.density = false;  // the column mode of the density field
  mapped.map = true;
  FrameSource a({path}, read), b({path}, mapped);
  glm::dvec3 lo_a, hi_a, lo_b, hi_b;
  a.support_bounds(lo_a, hi_a);
  b.support_bounds(lo_b, hi_b);
  EXPECT_EQ(lo_a, lo_b);
  EXPECT_EQ(hi_a, hi_b);
  Camera cam;
  cam.width = 64, cam.height = 48;
  cam.eye = 0.5 * (lo_a + hi_a) + glm::dvec3(0.2, 0.1, 2.0) * (hi_a - lo_a);
  cam.look_at = 0.5 * (lo_a + hi_a);
  const ViewTransform view(cam);
  const SourceFrame fa = a.acquire(view, Fidelity::Exact), fb = b.acquire(view, Fidelity::Exact);
  ASSERT_EQ(fa.batches.size(), 1u);
  EXPECT_TRUE(fa.columns.empty());
  ASSERT_EQ(fb.columns.size(), 1u);  // mapped
  EXPECT_TRUE(fb.batches.empty());
  EXPECT_EQ(fa.particles, fb.particles);
  RenderSettings settings;
  settings.mode = RenderMode::Column;
  settings.splat_max_radius_px = 4.0;
  const FrameRequest request{view, settings, 0.0, 0.0, path};
  const auto renderer = make_renderer("cpu");
  const FrameResult ra = render_frame(*renderer, request, fa);
  const FrameResult rb = render_frame(*renderer, request, fb);
  EXPECT_GT(ra.render.stats.particle_pixel_pairs, 0u);
  EXPECT_EQ(ra.render.image.pixels, rb.render.image.pixels);
  // The reference renderer takes ViewParticles: a copy of the mapped columns, the same image.
  const auto reference = make_renderer("reference");
  EXPECT_EQ(render_frame(*reference, request, fa).render.image.pixels,
            render_frame(*reference, request, fb).render.image.pixels);
}

// HDF5 and GADGET binary (format 1, written little endian) snapshots alike.
TEST(SnapshotSource, MappedSnapshotsGiveTheImageOfTheReadOnes) {
  for (const char* name : {"p.hdf5", "p.gadget"}) {
    SCOPED_TRACE(name);
    expect_mapped_image_as_read(name);
  }
  // A periodic box to wrap into is read: the mapped columns cannot hold its images.
  SourceOptions box;
  box.density = false;
  box.map = true;
  FrameSource c({kBox}, box);
  Camera cam;
  cam.width = 64, cam.height = 48;
  cam.eye = glm::dvec3(0.5, 0.5, 3.0);
  cam.look_at = glm::dvec3(0.5);
  const SourceFrame fc = c.acquire(ViewTransform(cam), Fidelity::Exact);
  EXPECT_TRUE(fc.columns.empty());
  EXPECT_EQ(fc.batches.size(), 2u);  // the snapshot and its periodic images
}

TEST(PrepareFrame, NearAndFarAreTheUsers) {
  const formats::ParticleBatch p = test::make_particles({.n = 2000, .seed = 3});
  Camera cam;
  cam.eye = {0.5, 0.5, 4.0};
  cam.look_at = {0.5, 0.5, 0.5};
  cam.width = cam.height = 32;
  const ViewTransform v(cam);
  const RenderSettings defaults;  // named, and the requests too: GCC 12 warned of temporaries
  const FrameRequest fit{v, defaults, 0.0, 0.0, "p"};
  const PreparedFrame fitted = prepare_frame(fit, p);
  EXPECT_GT(fitted.particles.size(), 1000u);
  EXPECT_GT(fitted.depth.z_far, fitted.depth.z_near);
  const FrameRequest given{v, defaults, 1.5, 9.0, "p"};
  const PreparedFrame user = prepare_frame(given, p);
  EXPECT_EQ(user.depth.z_near, 1.5);
  EXPECT_EQ(user.depth.z_far, 9.0);
  EXPECT_EQ(user.depth.z_uniform, 0.0);
  EXPECT_TRUE(std::isfinite(user.settings.absorption));  // resolved for the frame
  // A column frame's colour range is its image's (image.h), not the particles' values.
  ASSERT_EQ(user.settings.mode, RenderMode::Column);
  EXPECT_TRUE(std::isnan(user.settings.range_max));
  const FrameRequest backwards{v, defaults, 5.0, 2.0, "p"};
  EXPECT_THROW(prepare_frame(backwards, p), std::invalid_argument);
}

}  // namespace
}  // namespace sphstream::runtime
