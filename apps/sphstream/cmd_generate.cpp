// `sphstream generate plummer|stiff|dambreak`: synthetic SPH snapshots with analytic answers
// (see generate/plummer.h, generate/stiff_scene.h and generate/dam_break.h), written as GADGET
// HDF5 or GADGET-1.
#include <chrono>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "apps/sphstream/commands.h"
#include "apps/sphstream/option_checks.h"
#include "formats/snapshot_writer.h"
#include "generate/dam_break.h"
#include "generate/plummer.h"
#include "generate/plummer_stream.h"
#include "generate/stiff_scene.h"
#include "preprocess/progress.h"
#include "runtime/core/kernel.h"
#include "runtime/core/stage_timer.h"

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

// Where and how the snapshot is written, shared by every scene.
void add_output_options(CLI::App* cmd, GenerateArgs& a) {
  cmd->add_option("-o,--output", a.output, "Output snapshot file (with --files K: the base name)")
      ->required();
  cmd->add_option("--format", a.format,
                  "hdf5 (GADGET HDF5, SnapFormat 3) or gadget1 (GADGET binary format 1); default "
                  "from the extension: .hdf5/.h5 -> hdf5, else gadget1")
      ->check(CLI::IsMember({"hdf5", "gadget1"}));
  cmd->add_flag("--double", a.double_precision,
                "Store the float columns as float64 (HDF5 Coordinates are float64 always)");
  cmd->add_option("--files", a.files, "Split the snapshot over K files (NumFilesPerSnapshot)")
      ->capture_default_str()
      ->check(CLI::Range(1, 65536));
}

void add_kernel_option(CLI::App* cmd, std::string& kernel) {
  cmd->add_option("--kernel", kernel, "SPH kernel for the densities: m4 or wendland2")
      ->capture_default_str()
      ->check(CLI::IsMember({"m4", "wendland2"}));
}

// dambreak: the output options of GenerateArgs, the scene's own in DamBreakOptions.
struct DamBreakArgs {
  GenerateArgs out;
  gen::DamBreakOptions scene;
};

void add_dam_break_options(CLI::App* cmd, DamBreakArgs& a) {
  add_output_options(cmd, a.out);
  gen::DamBreakOptions& o = a.scene;
  cmd->add_option("--n", o.n, "About this many particles (the closest lattice count)")
      ->capture_default_str()
      ->check(above(0.0));
  cmd->add_option("--seed", o.seed, "Seed of the lattice jitter")->capture_default_str();
  cmd->add_option("--width", o.width, "Column width W along x (m)")
      ->capture_default_str()
      ->check(above(0.0));
  cmd->add_option("--depth", o.depth, "Column depth D along z (m; filled to a whole dx)")
      ->capture_default_str()
      ->check(above(0.0));
  cmd->add_option("--height", o.height, "Column height H along y, up (m; filled to a whole dx)")
      ->capture_default_str()
      ->check(above(0.0));
  cmd->add_option("--rho0", o.rho0, "Rest density (kg/m^3); mass = rho0 dx^3")
      ->capture_default_str()
      ->check(above(0.0));
  cmd->add_option("--gravity", o.gravity, "g for the hydrostatic pressure (m/s^2)")
      ->capture_default_str()
      ->check(at_least(0.0));
  cmd->add_option("--h-factor", o.h_factor, "Smoothing length h in units of the spacing dx")
      ->capture_default_str()
      ->check(above(0.0));
  cmd->add_option("--jitter", o.jitter, "Uniform position jitter, +- this many dx (0: exact)")
      ->capture_default_str()
      ->check(between(0.0, 0.1));
  cmd->add_option("--pressure-offset", o.pressure_offset,
                  "Subtracted from the pressure, in units of the bottom pressure rho0 g H "
                  "(0.5: negative in the top half)")
      ->check(finite())
      ->capture_default_str();
  add_kernel_option(cmd, a.out.kernel);
}

void add_common_options(CLI::App* cmd, GenerateArgs& a) {
  add_output_options(cmd, a);
  cmd->add_option("--n", a.n, "Number of particles")->capture_default_str()->check(above(0.0));
  cmd->add_option("--seed", a.seed, "Random seed (same seed, same particles)")
      ->capture_default_str();
  cmd->add_option("--scale", a.scale, "Plummer scale radius a (stiff: of the wide cluster)")
      ->capture_default_str()
      ->check(above(0.0));
  cmd->add_option("--mass", a.mass, "Total mass M (stiff: of the wide cluster)")
      ->capture_default_str()
      ->check(above(0.0));
  cmd->add_option("--center", a.center, "Centre offset X,Y,Z")
      ->delimiter(',')
      ->expected(3)
      ->check(finite())
      ->capture_default_str();
  cmd->add_option("--neighbours", a.neighbours,
                  "k: the support radius 2h is the distance to the k-th nearest particle "
                  "(the particle itself counted)")
      ->capture_default_str()
      ->check(CLI::Range(2, 100000));
  add_kernel_option(cmd, a.kernel);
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

// `detail`: how h and the densities were made, for the report line.
void write_and_report(const char* scene, const std::string& detail,
                      const formats::ParticleBatch& batch, const GenerateArgs& a,
                      double generate_s) {
  const formats::SnapshotWriteOptions w = base_write_options(a);
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<std::string> paths = formats::write_snapshot(a.output, batch, w);
  const double write_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf(
      "generate %s: %zu particles (%s) -> %s%s [%s, %s, %d file%s]; generated in %.2f s, "
      "written in %.2f s\n",
      scene, batch.size(), detail.c_str(), paths.front().c_str(), paths.size() > 1 ? " ..." : "",
      formats::snapshot_format_name(w.format), a.double_precision ? "float64" : "float32", a.files,
      a.files == 1 ? "" : "s", generate_s, write_s);
}

std::string knn_detail(const GenerateArgs& a) {
  return "k=" + std::to_string(a.neighbours) + ", " + a.kernel;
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
  const double total_s = runtime::seconds_since(t0);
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
      "two-cluster scene, dam-break water column)");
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
      ->check(at_least(0.0));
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
    write_and_report("plummer", knn_detail(*pa), b, *pa, runtime::seconds_since(t0));
  });

  auto sa = std::make_shared<GenerateArgs>();
  CLI::App* stiff = gen->add_subcommand(
      "stiff",
      "Stiff scene: a wide Plummer cluster and a dense one 2a beside it whose smoothing "
      "lengths are ~2e3 times smaller, all offset by --offset in every coordinate");
  add_common_options(stiff, *sa);
  stiff->add_option("--offset", sa->offset, "Added to every coordinate")
      ->check(finite())
      ->capture_default_str();
  stiff->add_option("--ratio", sa->scale_ratio, "Dense cluster scale / wide cluster scale")
      ->capture_default_str()
      ->check(above(0.0));
  stiff->add_option("--mass-ratio", sa->mass_ratio, "Dense cluster mass / wide cluster mass")
      ->capture_default_str()
      ->check(above(0.0));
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
    write_and_report("stiff", knn_detail(*sa), s.batch, *sa, runtime::seconds_since(t0));
  });

  auto da = std::make_shared<DamBreakArgs>();
  CLI::App* dam = gen->add_subcommand(
      "dambreak",
      "Dam-break water column at rest: a cubic lattice W x H x D (1 x 2 x 0.5 m) in the corner "
      "of a 4W tank, h = 1.3 dx, m = rho0 dx^3, SPH-summed Density, signed hydrostatic Pressure");
  add_dam_break_options(dam, *da);
  dam->callback([da] {
    gen::DamBreakOptions o = da->scene;
    o.kernel = runtime::parse_kernel(da->out.kernel);
    if (base_write_options(da->out).format == formats::SnapshotFormat::Gadget1)
      std::fprintf(stderr,
                   "generate dambreak: GADGET-1 has no Pressure block; it is not written\n");
    const auto t0 = std::chrono::steady_clock::now();
    const gen::DamBreakScene s = gen::make_dam_break(o);
    char detail[256];
    std::snprintf(detail, sizeof detail,
                  "lattice %lld x %lld x %lld, dx %.6g, h %.6g, m %.6g, column %.4g x %.4g x %.4g "
                  "in a tank %.4g wide, p_offset %.6g Pa, %s",
                  static_cast<long long>(s.lattice[0]), static_cast<long long>(s.lattice[1]),
                  static_cast<long long>(s.lattice[2]), s.dx, s.h, s.mass, s.width, s.height,
                  s.depth, 4.0 * s.width, s.p_offset, da->out.kernel.c_str());
    write_and_report("dambreak", detail, s.batch, da->out, runtime::seconds_since(t0));
  });
}

}  // namespace sphstream::app
