// `sphstream generate plummer|stiff`: synthetic SPH snapshots with analytic answers (see
// generate/plummer.h and generate/stiff_scene.h), written as GADGET HDF5 or GADGET-1.
#include <chrono>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "apps/sphstream/commands.h"
#include "formats/snapshot_writer.h"
#include "generate/plummer.h"
#include "generate/plummer_stream.h"
#include "generate/stiff_scene.h"
#include "preprocess/progress.h"
#include "runtime/core/kernel.h"

namespace sphstream::app {
namespace {

struct GenerateArgs {
  std::string output;
  std::string format;  // "" = from the extension
  bool double_precision = false;
  std::uint64_t n = 100000;
  std::uint64_t seed = 1;
  double scale = 1.0, mass = 1.0;
  std::vector<double> center{0, 0, 0};
  int neighbours = 64;
  int files = 1;
  std::string kernel = "m4";
  // plummer only
  double truncation = 50.0;
  std::string smoothing = "auto";
  // stiff only
  double offset = 1e9, scale_ratio = 5e-4, mass_ratio = 1e-2;
};

void add_common_options(CLI::App* cmd, GenerateArgs& a) {
  cmd->add_option("-o,--output", a.output, "Output snapshot file (with --files K: the base name)")
      ->required();
  cmd->add_option("--format", a.format,
                  "hdf5 (GADGET HDF5, SnapFormat 3) or gadget1 (GADGET binary format 1); default "
                  "from the extension: .hdf5/.h5 -> hdf5, else gadget1")
      ->check(CLI::IsMember({"hdf5", "gadget1"}));
  cmd->add_flag("--double", a.double_precision,
                "Store the float columns as float64 (HDF5 Coordinates are float64 always)");
  cmd->add_option("--n", a.n, "Number of particles")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--seed", a.seed, "Random seed (same seed, same particles)")
      ->capture_default_str();
  cmd->add_option("--scale", a.scale, "Plummer scale radius a (stiff: of the wide cluster)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--mass", a.mass, "Total mass M (stiff: of the wide cluster)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--center", a.center, "Centre offset X,Y,Z")
      ->delimiter(',')
      ->expected(3)
      ->capture_default_str();
  cmd->add_option("--neighbours", a.neighbours,
                  "k: the support radius 2h is the distance to the k-th nearest particle "
                  "(the particle itself counted)")
      ->capture_default_str()
      ->check(CLI::Range(2, 100000));
  cmd->add_option("--files", a.files, "Split the snapshot over K files (NumFilesPerSnapshot)")
      ->capture_default_str()
      ->check(CLI::Range(1, 65536));
  cmd->add_option("--kernel", a.kernel, "SPH kernel for the densities: m4 or wendland2")
      ->capture_default_str()
      ->check(CLI::IsMember({"m4", "wendland2"}));
}

// Above this many particles `--smoothing auto` streams with analytic h: the kNN search holds
// the whole sample (about 150 bytes per particle with its kd-tree) and takes ~5 us per particle.
constexpr std::uint64_t kMaxAutoKnn = 10000000;

formats::SnapshotWriteOptions base_write_options(const GenerateArgs& a) {
  formats::SnapshotWriteOptions w;
  w.format = a.format.empty()     ? formats::snapshot_format_from_path(a.output)
             : a.format == "hdf5" ? formats::SnapshotFormat::GadgetHdf5
                                  : formats::SnapshotFormat::Gadget1;
  w.double_precision = a.double_precision;
  w.files = a.files;
  return w;
}

void write_and_report(const char* scene, const formats::ParticleBatch& batch, const GenerateArgs& a,
                      double generate_s) {
  const formats::SnapshotWriteOptions w = base_write_options(a);
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<std::string> paths = formats::write_snapshot(a.output, batch, w);
  const double write_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf(
      "generate %s: %zu particles (k=%d, %s) -> %s%s [%s, %s, %d file%s]; generated in %.2f s, "
      "written in %.2f s\n",
      scene, batch.size(), a.neighbours, a.kernel.c_str(), paths.front().c_str(),
      paths.size() > 1 ? " ..." : "", formats::snapshot_format_name(w.format),
      a.double_precision ? "float64" : "float32", a.files, a.files == 1 ? "" : "s", generate_s,
      write_s);
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// --smoothing analytic: sample, fill h and density and write block by block (plummer_stream.h).
void stream_and_report(const gen::PlummerOptions& o, const GenerateArgs& a) {
  const formats::SnapshotWriteOptions w =
      gen::plummer_stream_write_options(o, base_write_options(a));
  const auto t0 = std::chrono::steady_clock::now();
  auto writer = formats::open_snapshot_writer(a.output, w);
  preprocess::Progress progress(stderr, "generate", o.n);
  gen::PlummerStreamOptions s;
  std::uint64_t reported = 0;
  s.progress = [&](std::uint64_t written) {
    progress.advance(written - reported);
    reported = written;
  };
  gen::stream_plummer(o, *writer, s);
  writer->close();
  progress.finish();
  const double total_s = seconds_since(t0);
  std::printf(
      "generate plummer: %llu particles (analytic h for k=%d, streamed) -> %s%s [%s, %s, %d "
      "file%s]; generated and written in %.2f s (%.3g particles/s)\n",
      static_cast<unsigned long long>(o.n), a.neighbours, writer->paths().front().c_str(),
      writer->paths().size() > 1 ? " ..." : "", formats::snapshot_format_name(w.format),
      a.double_precision ? "float64" : "float32", a.files, a.files == 1 ? "" : "s", total_s,
      static_cast<double>(o.n) / total_s);
}

}  // namespace

void add_generate_command(CLI::App& app) {
  CLI::App* gen = app.add_subcommand(
      "generate",
      "Generate synthetic SPH snapshots with analytic answers (Plummer sphere, stiff "
      "two-cluster scene)");
  gen->require_subcommand(1);

  auto pa = std::make_shared<GenerateArgs>();
  CLI::App* plummer =
      gen->add_subcommand("plummer",
                          "Plummer sphere: equal masses M/N, kNN smoothing lengths, SPH densities, "
                          "InternalEnergy of the gas sphere in hydrostatic equilibrium");
  add_common_options(plummer, *pa);
  plummer
      ->add_option("--truncate", pa->truncation,
                   "Truncation radius in units of a (0: none); 50 loses 6.0e-4 of the mass")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  plummer
      ->add_option("--smoothing", pa->smoothing,
                   "knn: h from the k nearest neighbours and SPH-summed densities (holds the "
                   "whole sample in memory); analytic: h and density from the analytic profile, "
                   "streamed block by block in constant memory (any --n); auto: knn up to 1e7 "
                   "particles, analytic above")
      ->capture_default_str()
      ->check(CLI::IsMember({"auto", "knn", "analytic"}));
  plummer->callback([pa] {
    gen::PlummerOptions o;
    o.n = pa->n;
    o.seed = pa->seed;
    o.scale = pa->scale;
    o.mass = pa->mass;
    o.center = {pa->center[0], pa->center[1], pa->center[2]};
    o.truncation = pa->truncation;
    o.neighbours = pa->neighbours;
    o.kernel = runtime::parse_kernel(pa->kernel);
    const bool analytic =
        pa->smoothing == "analytic" || (pa->smoothing == "auto" && pa->n > kMaxAutoKnn);
    if (analytic) return stream_and_report(o, *pa);
    const auto t0 = std::chrono::steady_clock::now();
    const formats::ParticleBatch b = gen::make_plummer(o);
    write_and_report("plummer", b, *pa, seconds_since(t0));
  });

  auto sa = std::make_shared<GenerateArgs>();
  CLI::App* stiff = gen->add_subcommand(
      "stiff",
      "Stiff scene: a wide Plummer cluster and a dense one 2a beside it whose smoothing "
      "lengths are ~2e3 times smaller, all offset by --offset in every coordinate");
  add_common_options(stiff, *sa);
  stiff->add_option("--offset", sa->offset, "Added to every coordinate")->capture_default_str();
  stiff->add_option("--ratio", sa->scale_ratio, "Dense cluster scale / wide cluster scale")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  stiff->add_option("--mass-ratio", sa->mass_ratio, "Dense cluster mass / wide cluster mass")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  stiff->callback([sa] {
    gen::StiffOptions o;
    o.n = sa->n;
    o.seed = sa->seed;
    o.scale = sa->scale;
    o.mass = sa->mass;
    o.scale_ratio = sa->scale_ratio;
    o.mass_ratio = sa->mass_ratio;
    o.offset = sa->offset;
    o.center = {sa->center[0], sa->center[1], sa->center[2]};
    o.neighbours = sa->neighbours;
    o.kernel = runtime::parse_kernel(sa->kernel);
    const auto t0 = std::chrono::steady_clock::now();
    const gen::StiffScene s = gen::make_stiff(o);
    write_and_report("stiff", s.batch, *sa, seconds_since(t0));
  });
}

}  // namespace sphstream::app
