// The pass sequence of build_store(); see builder.h.
#include "preprocess/builder.h"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <filesystem>
#include <limits>
#include <map>
#include <numeric>
#include <stdexcept>

#include "formats/store_writer.h"
#include "preprocess/chunk_files.h"
#include "preprocess/count_pass.h"
#include "preprocess/memory_budget.h"

namespace sphstream::preprocess {
namespace {

std::vector<formats::ColumnSchema> store_schema(const ChunkLayout& layout) {
  std::vector<formats::ColumnSchema> s = {{"position", 3, "float64x3", "input length unit"},
                                          {"SmoothingLength", 1, "float", "input length unit"},
                                          {"Masses", 1, "float", "input mass unit"}};
  if (layout.density) s.push_back({"Density", 1, "float", "input density unit"});
  for (const auto& f : layout.fields) s.push_back({f, 1, "float", "unknown"});
  return s;
}

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buf;
}

// Reads the whole input into one batch with pre-sized columns (no growth copies).
formats::ParticleBatch read_all(formats::SnapshotReader& input, const ChunkLayout& layout,
                                std::uint64_t batch_particles, std::FILE* progress_stream) {
  const std::uint64_t count = input.info().count;
  formats::ParticleBatch all;
  std::vector<std::vector<double>*> dst = {&all.x, &all.y, &all.z, &all.h, &all.mass};
  if (layout.density) dst.push_back(&all.density);
  for (const auto& f : layout.fields) dst.push_back(&all.fields[f]);
  for (auto* d : dst) d->resize(count);
  Progress progress(progress_stream, "read", count);
  for (std::uint64_t first = 0; first < count; first += batch_particles) {
    const std::uint64_t n = std::min<std::uint64_t>(batch_particles, count - first);
    const formats::ParticleBatch b = input.read(first, n);
    std::vector<const std::vector<double>*> src = {&b.x, &b.y, &b.z, &b.h, &b.mass};
    if (layout.density) src.push_back(&b.density);
    for (const auto& f : layout.fields) src.push_back(&b.fields.at(f));
    for (std::size_t k = 0; k < dst.size(); ++k)
      std::copy(src[k]->begin(), src[k]->end(), dst[k]->begin() + first);
    progress.advance(n);
  }
  return all;
}

// The levels above the chunks: cell (level, code) is a chunk (its root's representatives are
// read back from the spill file), or the parent of cells that hold chunks (chunks are sorted by
// key and disjoint). Runs alone, so held representatives are charged to the budget, not awaited.
struct UpperLevels {
  const std::vector<Chunk>& chunks;
  std::vector<SubtreeResult>& results;  // per chunk: scale and subtree count (no particles)
  const std::vector<std::uint64_t>& rep_counts;
  const ChunkDirectory& dir;
  const ChunkLayout& layout;
  const RootCube& cube;
  const TreeConfig& config;
  NodeSink& sink;
  MemoryBudget& budget;
  std::uint64_t bytes_per_rep;

  std::vector<Chunk>::const_iterator first_at(std::uint64_t key) const {
    return std::lower_bound(chunks.begin(), chunks.end(), key, [](const Chunk& c, std::uint64_t k) {
      return key_begin(c.level, c.code) < k;
    });
  }

  SubtreeResult build(int level, std::uint64_t code) {
    const auto first = first_at(key_begin(level, code));
    if (first != chunks.end() && first->level == level && first->code == code) {
      const std::size_t c = first - chunks.begin();
      SubtreeResult r = std::move(results[c]);
      r.particles = read_node_particles(dir.root_file(c), rep_counts[c], layout);
      return r;
    }
    std::vector<SubtreeResult> children(8);
    std::vector<MemoryBudget::Grant> held;
    for (int o = 0; o < 8; ++o) {
      const std::uint64_t child = code * 8 + o;
      const auto it = first_at(key_begin(level + 1, child));
      if (it == chunks.end() || key_begin(it->level, it->code) >= key_end(level + 1, child))
        continue;
      children[o] = build(level + 1, child);
      held.push_back(budget.charge(children[o].particles.size() * bytes_per_rep));
    }
    return make_inner(children, level, code, cube, config, sink);
  }
};

// The out-of-core passes over one cell (the root, or an oversized chunk split again): count
// onto a grid inside the cell, chunk it to the budget, distribute into chunk files, build the
// chunks (in parallel; one still too large for the budget recursively, alone), then the levels
// between the chunks and the cell.
struct OutOfCore {
  const RootCube& cube;
  const ChunkLayout& layout;
  const PreprocessConfig& config;
  MemoryBudget& budget;
  NodeSink& sink;
  Progress& progress;
  PreprocessStats& stats;
  std::uint64_t bpp_in, bpp_build, batch, usable;

  std::uint64_t reps_max() const {
    const std::uint64_t g = config.tree.merge.grid;
    return g * g * g;
  }
  std::uint64_t chunk_bytes(std::uint64_t count) const {
    return count * bpp_build + std::min(count, reps_max()) * (bpp_in + 8);
  }

  SubtreeResult build_cell(formats::SnapshotReader& source, int level, std::uint64_t code,
                           const ChunkDirectory& dir, bool top) {
    std::FILE* pass_progress = top ? config.progress : nullptr;
    int grid_level = std::min(config.grid_level, config.tree.max_level - level);
    while (grid_level > 1 && (std::uint64_t(1) << (3 * grid_level)) * 14 > usable / 8) --grid_level;
    const std::uint64_t threads = std::max(1, tbb::this_task_arena::max_concurrency());
    std::uint64_t max_chunk =
        std::max<std::uint64_t>(config.tree.leaf_capacity, usable / 2 / threads / bpp_build);
    // At least ~8 chunks per thread, for load balance (the tree does not depend on it).
    max_chunk = std::min(max_chunk, std::max<std::uint64_t>(config.tree.leaf_capacity,
                                                            source.info().count / (8 * threads)));
    if (config.max_chunk_particles)
      max_chunk = std::max<std::uint64_t>(config.tree.leaf_capacity,
                                          std::min(max_chunk, config.max_chunk_particles));
    std::vector<Chunk> chunks;
    {
      MemoryBudget::Grant grid_grant = budget.acquire((std::uint64_t(1) << (3 * grid_level)) * 14);
      const CountGrid grid =
          count_pass(source, cube, {grid_level, level, code, batch, pass_progress});
      chunks = make_chunks(grid, max_chunk);
    }
    stats.chunks += chunks.size();
    {
      MemoryBudget::Grant buffers = budget.acquire(usable / 4);
      distribute_pass(source, cube, chunks, layout, dir,
                      {batch, buffers.bytes() / 2, pass_progress});
    }
    std::vector<SubtreeResult> results(chunks.size());
    std::vector<std::uint64_t> rep_counts(chunks.size());
    auto spill = [&](std::size_t c) {
      rep_counts[c] = results[c].particles.size();
      write_node_particles(dir.root_file(c), results[c].particles, layout);
      results[c].particles = NodeParticles{};
    };
    // Chunks more than twice the planned size (a grid cell denser than the budget allows) go
    // through the passes again, one at a time; one at the deepest level is built as it is.
    std::vector<std::size_t> order;
    for (std::size_t c = 0; c < chunks.size(); ++c) {
      if (chunks[c].count > 2 * max_chunk && chunks[c].level < config.tree.max_level) {
        {
          ++stats.split_again;
          ChunkDirectory sub(dir, c);
          ChunkFileSource part(dir.file(c), chunks[c].count, layout);
          results[c] = build_cell(part, chunks[c].level, chunks[c].code, sub, false);
        }
        std::remove(dir.file(c).c_str());
        spill(c);
      } else {
        order.push_back(c);
      }
    }
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      return chunks[a].count > chunks[b].count;
    });
    TreeConfig chunk_tree = config.tree;
    // No nested parallelism inside a chunk: a task waiting for memory must never hold up a
    // task that would release it.
    chunk_tree.parallel_threshold = std::numeric_limits<std::size_t>::max();
    tbb::parallel_for(std::size_t(0), order.size(), [&](std::size_t k) {
      const std::size_t c = order[k];
      const Chunk& chunk = chunks[c];
      MemoryBudget::Grant g = budget.acquire(chunk_bytes(chunk.count));
      {
        formats::ParticleBatch p = read_chunk_file(dir.file(c), chunk.count, layout);
        const std::vector<std::uint64_t> keys = sort_by_key(p, cube);
        results[c] =
            build_subtree(p, keys, 0, p.size(), chunk.level, chunk.code, cube, chunk_tree, sink);
      }
      spill(c);
      progress.advance(chunk.count);
    });
    UpperLevels upper{chunks, results,     rep_counts, dir,    layout,
                      cube,   config.tree, sink,       budget, bpp_in + 8};
    return upper.build(level, code);
  }
};

}  // namespace

PreprocessStats build_store(formats::SnapshotReader& input, const std::string& store_path,
                            const PreprocessConfig& config_in) {
  const auto start = std::chrono::steady_clock::now();
  PreprocessConfig config = config_in;
  tune_allocator_for_budget();
  config.tree.merge.kernel_variance = kernel_variance_of(config.kernel);
  remove_stale_temporaries(store_path);

  const std::uint64_t baseline = current_rss_bytes();
  const std::uint64_t allowance = config.memory / 20 + baseline;
  if (config.memory < allowance + (8u << 20))
    throw std::invalid_argument("memory budget " + std::to_string(config.memory >> 20) +
                                " MiB is too small: the process already holds " +
                                std::to_string(baseline >> 20) + " MiB");
  MemoryBudget budget(config.memory - allowance);
  const std::uint64_t avail = budget.total();

  const std::uint64_t count = input.info().count;
  if (count == 0) throw std::invalid_argument("the input holds no particles of that type");
  const ChunkLayout probe = ChunkLayout::of(input.read(0, std::min<std::uint64_t>(count, 16)));
  const std::uint64_t bpp_in = 8 * probe.columns();
  // Build bytes per particle: the batch, keys, sort order, one permutation column, leaf copies
  // and allocator slack.
  const std::uint64_t bpp_build = (bpp_in + 40) * 5 / 4;
  const std::uint64_t batch =
      std::clamp<std::uint64_t>(avail / 8 / (2 * bpp_in), 1024, std::uint64_t(1) << 20);
  MemoryBudget::Grant read_grant = budget.acquire(batch * 2 * bpp_in);

  const InputSummary summary = scan_input(input, {batch, config.progress});
  const RootCube cube = make_root_cube(summary.lo, summary.hi);
  formats::StoreWriter writer(store_path, store_schema(summary.layout), config.zstd_level,
                              config.lossless);
  NodeSink sink(writer);
  PreprocessStats stats;
  stats.particles = count;
  stats.input_particle_bytes = count * bpp_in;

  const bool fits = count * bpp_build <= avail - read_grant.bytes();
  if (fits && !config.force_chunked) {
    MemoryBudget::Grant grant = budget.acquire(count * bpp_build);
    formats::ParticleBatch all = read_all(input, summary.layout, batch, config.progress);
    read_grant.release();
    const std::vector<std::uint64_t> keys = sort_by_key(all, cube);
    Progress progress(config.progress, "build", count);
    build_subtree(all, keys, 0, count, 0, 0, cube, config.tree, sink);
    progress.advance(count);
  } else {
    Progress progress(config.progress, "build", count);
    ChunkDirectory dir(store_path);
    OutOfCore ooc{cube,
                  summary.layout,
                  config,
                  budget,
                  sink,
                  progress,
                  stats,
                  bpp_in,
                  bpp_build,
                  batch,
                  avail - read_grant.bytes()};
    ooc.build_cell(input, 0, 0, dir, true);
    progress.finish();
  }

  std::vector<formats::NodeRecord> table = assemble_table(sink.take());
  formats::StoreHeader header;
  header.root_lo = cube.lo;
  for (int a = 0; a < 3; ++a) header.root_hi[a] = cube.lo[a] + cube.side;
  header.data_lo = summary.lo;
  header.data_hi = summary.hi;
  header.particle_count = count;
  header.total_mass = summary.total_mass;
  header.box_size = input.info().box_size;
  header.kernel = config.kernel;
  header.kernel_variance = config.tree.merge.kernel_variance;
  header.leaf_capacity = config.tree.leaf_capacity;
  header.merge_grid = static_cast<std::uint32_t>(config.tree.merge.grid);
  for (const auto& n : table) header.depth = std::max(header.depth, n.level);
  header.provenance = config.provenance;
  if (header.provenance.created.empty()) header.provenance.created = utc_now();
  if (header.provenance.software.empty()) header.provenance.software = "sphstream 0.1.0";
  if (header.provenance.input_format.empty()) header.provenance.input_format = input.info().format;
  if (header.provenance.hsml_convention.empty())
    header.provenance.hsml_convention = input.info().hsml_convention;
  if (header.provenance.inputs.empty()) header.provenance.inputs = input.info().files;
  stats.payload_bytes = writer.payload_bytes();
  stats.raw_bytes = writer.raw_bytes();
  writer.finish(header, table);

  stats.nodes = table.size();
  stats.depth = header.depth;
  stats.store_bytes = std::filesystem::file_size(store_path);
  stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  stats.budget_bytes = budget.total();
  stats.budget_peak = budget.peak();
  stats.overcommitted = budget.overcommitted();
  stats.peak_rss = peak_rss_bytes();
  return stats;
}

}  // namespace sphstream::preprocess
