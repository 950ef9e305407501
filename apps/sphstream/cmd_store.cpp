// `sphstream preprocess | info | verify`: thin CLI over preprocess::build_store(),
// formats::StoreReader and formats::verify_store().
#include <glob.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "apps/sphstream/option_checks.h"
#include "apps/sphstream/store_commands.h"
#include "formats/output_guard.h"
#include "formats/snapshot_reader.h"
#include "formats/store_reader.h"
#include "preprocess/builder.h"
#include "preprocess/memory_budget.h"

namespace sphstream::app {
namespace {

struct PreprocessArgs {
  std::vector<std::string> inputs;
  std::string output;
  std::string memory = "2G";
  int threads = 0;
  std::vector<std::string> fields;
  int type = 0;
  std::uint32_t leaf_capacity = 4096;
  int merge_grid = 16;
  std::string kernel = "m4";
  int zstd_level = 3;
  bool lossless = false;
  bool force = false;
};

// "snap.10.hdf5" after "snap.2.hdf5": digit runs compare as numbers.
bool natural_less(const std::string& a, const std::string& b) {
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (std::isdigit(static_cast<unsigned char>(a[i])) &&
        std::isdigit(static_cast<unsigned char>(b[j]))) {
      std::size_t ie = i, je = j;
      while (ie < a.size() && std::isdigit(static_cast<unsigned char>(a[ie]))) ++ie;
      while (je < b.size() && std::isdigit(static_cast<unsigned char>(b[je]))) ++je;
      const std::string na = a.substr(i, ie - i), nb = b.substr(j, je - j);
      const auto ta = na.find_first_not_of('0'), tb = nb.find_first_not_of('0');
      const std::string sa = ta == std::string::npos ? "" : na.substr(ta);
      const std::string sb = tb == std::string::npos ? "" : nb.substr(tb);
      if (sa.size() != sb.size()) return sa.size() < sb.size();
      if (sa != sb) return sa < sb;
      i = ie;
      j = je;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i;
      ++j;
    }
  }
  return a.size() - i < b.size() - j;
}

// Inputs as given, with glob patterns (quoted on the command line) expanded in natural order.
std::vector<std::string> expand_inputs(const std::vector<std::string>& inputs) {
  std::vector<std::string> out;
  for (const auto& in : inputs) {
    if (in.find_first_of("*?[") == std::string::npos) {
      out.push_back(in);
      continue;
    }
    glob_t g{};
    const int rc = ::glob(in.c_str(), 0, nullptr, &g);
    std::vector<std::string> hits(g.gl_pathv, g.gl_pathv + (rc == 0 ? g.gl_pathc : 0));
    ::globfree(&g);
    if (hits.empty()) throw std::invalid_argument(in + ": no file matches");
    std::sort(hits.begin(), hits.end(), natural_less);
    out.insert(out.end(), hits.begin(), hits.end());
  }
  return out;
}

std::string command_line(const PreprocessArgs& a, const std::vector<std::string>& inputs) {
  std::string s = "sphstream preprocess";
  for (const auto& i : inputs) s += " " + i;
  s += " -o " + a.output + " --memory " + a.memory + " --type " + std::to_string(a.type);
  if (a.threads) s += " --threads " + std::to_string(a.threads);
  if (!a.fields.empty()) {
    s += " --fields ";
    for (std::size_t k = 0; k < a.fields.size(); ++k) s += (k ? "," : "") + a.fields[k];
  }
  s += " --leaf-capacity " + std::to_string(a.leaf_capacity) + " --merge-grid " +
       std::to_string(a.merge_grid) + " --kernel " + a.kernel;
  return s;
}

void run_preprocess(const PreprocessArgs& a) {
  std::optional<tbb::global_control> threads;
  if (a.threads > 0)
    threads.emplace(tbb::global_control::max_allowed_parallelism, std::size_t(a.threads));
  const std::vector<std::string> inputs = expand_inputs(a.inputs);
  formats::OutputGuard(inputs, a.force).claim("-o", a.output, formats::OutputKind::Store);
  formats::ReadOptions read;
  read.particle_type = a.type;
  read.fields = a.fields;
  auto reader = formats::open_snapshot(inputs, read);

  preprocess::PreprocessConfig cfg;
  cfg.memory = size_option("--memory", a.memory, false);
  cfg.tree.leaf_capacity = a.leaf_capacity;
  cfg.tree.merge.grid = a.merge_grid;
  cfg.kernel = a.kernel;
  cfg.zstd_level = a.zstd_level;
  cfg.lossless = a.lossless;
  cfg.progress = stderr;
  cfg.provenance.inputs = inputs;
  cfg.provenance.command = command_line(a, inputs);
  const preprocess::PreprocessStats s = preprocess::build_store(*reader, a.output, cfg);

  std::uint64_t in_bytes = 0;
  for (const auto& f : inputs) in_bytes += std::filesystem::file_size(f);
  const double mb = 1e6, t = std::max(s.seconds, 1e-9);
  std::printf("preprocess: %llu particles -> %s in %.2f s: %.3g particles/s\n",
              static_cast<unsigned long long>(s.particles), a.output.c_str(), s.seconds,
              s.particles / t);
  std::printf("  in  %.1f MB (%.1f MB/s)   out %.1f MB (%.1f MB/s)\n", in_bytes / mb,
              in_bytes / mb / t, s.store_bytes / mb, s.store_bytes / mb / t);
  std::printf(
      "  compression %.2fx (input files / store; %.2fx of the particles as float64)   "
      "%.1f bytes/particle\n",
      double(in_bytes) / s.store_bytes, double(s.input_particle_bytes) / s.store_bytes,
      double(s.store_bytes) / s.particles);
  std::printf("  peak RSS %.1f MiB (budget %.0f MiB)   nodes %llu   depth %u   chunks %llu%s\n",
              s.peak_rss / 1048576.0, cfg.memory / 1048576.0,
              static_cast<unsigned long long>(s.nodes), s.depth,
              static_cast<unsigned long long>(s.chunks), s.chunks ? "" : " (built in memory)");
  if (s.split_again)
    std::printf("  %llu dense chunk(s) split again by a further round of passes\n",
                static_cast<unsigned long long>(s.split_again));
  if (s.overcommitted)
    std::printf("  warning: %llu chunk(s) needed more than the memory budget\n",
                static_cast<unsigned long long>(s.overcommitted));
}

void run_info(const std::string& path) {
  const formats::StoreReader store(path);
  const formats::StoreHeader& h = store.header();
  std::printf("%s: sphstream LOD store, format version %u, %llu bytes\n", path.c_str(), h.version,
              static_cast<unsigned long long>(store.preamble().file_size));
  std::printf("particles %llu   total mass %.9g   kernel %s (c_W %.3g)   h: %s\n",
              static_cast<unsigned long long>(h.particle_count), h.total_mass, h.kernel.c_str(),
              h.kernel_variance, h.smoothing_length.c_str());
  std::printf("data bounds [%.9g %.9g %.9g] - [%.9g %.9g %.9g]\n", h.data_lo[0], h.data_lo[1],
              h.data_lo[2], h.data_hi[0], h.data_hi[1], h.data_hi[2]);
  if (h.box_size > 0.0) std::printf("periodic box side %.9g\n", h.box_size);
  std::printf("root cube   [%.9g %.9g %.9g] side %.9g\n", h.root_lo[0], h.root_lo[1], h.root_lo[2],
              h.root_hi[0] - h.root_lo[0]);
  std::printf("provenance: %s\n  created %s by %s; input format %s (%s)\n",
              h.provenance.command.c_str(), h.provenance.created.c_str(),
              h.provenance.software.c_str(), h.provenance.input_format.c_str(),
              h.provenance.hsml_convention.c_str());
  std::printf("tree: %llu nodes, depth %u, leaf capacity %u, merge grid %u^3\n",
              static_cast<unsigned long long>(h.node_count), h.depth, h.leaf_capacity,
              h.merge_grid);
  struct Level {
    std::uint64_t nodes = 0, leaves = 0, particles = 0;
    double scale_min = 1e308, scale_max = 0, disp_max = 0;
  };
  std::map<std::uint32_t, Level> levels;
  std::vector<std::uint64_t> column_bytes(h.columns.size(), 0);
  std::uint64_t q32 = 0;
  for (const auto& n : store.nodes()) {
    Level& l = levels[n.level];
    ++l.nodes;
    l.leaves += n.leaf();
    l.particles += n.count;
    l.scale_min = std::min(l.scale_min, n.scale);
    l.scale_max = std::max(l.scale_max, n.scale);
    l.disp_max = std::max(l.disp_max, n.displacement);
    for (std::size_t c = 0; c < n.columns.size(); ++c) column_bytes[c] += n.columns[c].size;
    q32 += n.columns[0].encoding == formats::ColumnEncoding::Q32;
  }
  std::printf(
      "  level    nodes   leaves    particles   scale min..max          max displacement\n");
  for (const auto& [lv, l] : levels)
    std::printf("  %5u %8llu %8llu %12llu   %.4g..%.4g   %.4g\n", lv,
                static_cast<unsigned long long>(l.nodes), static_cast<unsigned long long>(l.leaves),
                static_cast<unsigned long long>(l.particles), l.scale_min, l.scale_max, l.disp_max);
  std::printf("columns (compressed bytes, bytes per particle):\n");
  for (std::size_t c = 0; c < h.columns.size(); ++c)
    std::printf("  %-20s %12llu  %6.2f   %s, %s\n", h.columns[c].name.c_str(),
                static_cast<unsigned long long>(column_bytes[c]),
                double(column_bytes[c]) / std::max<std::uint64_t>(1, h.particle_count),
                h.columns[c].type.c_str(), h.columns[c].units.c_str());
  std::printf("positions quantised (k-bit integers) in %llu of %llu nodes, float64 in the rest\n",
              static_cast<unsigned long long>(q32),
              static_cast<unsigned long long>(store.nodes().size()));
}

}  // namespace

void add_preprocess_command(CLI::App& app) {
  auto a = std::make_shared<PreprocessArgs>();
  CLI::App* c = app.add_subcommand(
      "preprocess", "Convert snapshots into a chunked, zstd-compressed LOD store (out of core)");
  c->add_option("inputs", a->inputs,
                "Snapshot files (all parts of a multi-file snapshot; glob patterns allowed)")
      ->required()
      ->expected(-1);
  c->add_option("-o,--output", a->output, "The store file to create")->required();
  c->add_flag("--force", a->force,
              "Replace an existing output file that is not a store (an input is never replaced)");
  c->add_option("--memory", a->memory, "Memory budget for the whole process, e.g. 512M, 2G")
      ->capture_default_str();
  c->add_option("--threads", a->threads, "Worker threads (0 = all cores)")->capture_default_str();
  c->add_option("--fields", a->fields, "Extra fields to keep, comma separated ('*' = all)")
      ->delimiter(',');
  c->add_option("--type", a->type, "Particle type (GADGET PartType)")->capture_default_str();
  c->add_option("--leaf-capacity", a->leaf_capacity, "Most particles in a leaf")
      ->capture_default_str()
      ->check(CLI::Range(1u, 1u << 24));
  c->add_option("--merge-grid", a->merge_grid, "Inner nodes hold one particle per cell of G^3")
      ->capture_default_str()
      ->check(CLI::Range(1, 64));
  c->add_option("--kernel", a->kernel, "SPH kernel of the data: m4 or wendland2")
      ->capture_default_str()
      ->check(CLI::IsMember({"m4", "wendland2"}));
  c->add_flag("--lossless", a->lossless,
              "Store every column as float64 (no position quantisation): renders from the store "
              "at full detail then equal the in-core render");
  c->add_option("--zstd-level", a->zstd_level, "zstd compression level")
      ->capture_default_str()
      ->check(CLI::Range(1, 19));
  c->callback([a] { run_preprocess(*a); });
}

void add_info_command(CLI::App& app) {
  auto path = std::make_shared<std::string>();
  CLI::App* c = app.add_subcommand("info", "Print a LOD store's header and tree statistics");
  c->add_option("store", *path, "The store file")->required();
  c->callback([path] { run_info(*path); });
}

void add_verify_command(CLI::App& app) {
  auto path = std::make_shared<std::string>();
  CLI::App* c =
      app.add_subcommand("verify", "Check every checksum and structural invariant of a LOD store");
  c->add_option("store", *path, "The store file")->required();
  c->callback([path] {
    const formats::VerifyReport r = formats::verify_store(*path);
    if (!r.ok) throw std::runtime_error(*path + ": verify failed: " + r.message);
    std::printf("%s: %s, %.1f MB of payload\n", path->c_str(), r.message.c_str(),
                r.payload_bytes / 1e6);
  });
}

}  // namespace sphstream::app
