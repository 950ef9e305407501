// The first passes over the input (after PotreeConverter 2.0's chunker): a scan for the bounds,
// total mass and columns; a counting pass of particles per cell of a coarse grid (2^L per axis,
// cells indexed by Morton code so that the pyramid above is sums of 8 consecutive cells); and the
// chunking of that grid into octree cells holding at most max_chunk particles each.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "formats/particle_batch.h"
#include "formats/snapshot_reader.h"
#include "preprocess/octree_key.h"
#include "preprocess/progress.h"

namespace sphstream::preprocess {

// The input's columns, which are also the rows of a chunk file: x y z h m [rho] fields…
struct ChunkLayout {
  bool density = false;
  std::vector<std::string> fields;  // names, in ParticleBatch::fields (sorted) order
  std::size_t columns() const { return 5 + (density ? 1 : 0) + fields.size(); }
  static ChunkLayout of(const formats::ParticleBatch& b);
};

struct ScanConfig {
  std::uint64_t batch_particles = 1 << 20;  // particles per read()
  std::FILE* progress = nullptr;
};

struct InputSummary {
  std::uint64_t count = 0;
  std::array<double, 3> lo{}, hi{};  // tight position bounds
  double total_mass = 0;
  ChunkLayout layout;
};

InputSummary scan_input(formats::SnapshotReader& input, const ScanConfig& config);

// Counting inside the cell (base_level, base_code) — the root, or an oversized chunk being split
// again — whose particles are all the input's.
struct CountConfig {
  int grid_level = 7;  // 128³ cells, relative to the base cell
  int base_level = 0;
  std::uint64_t base_code = 0;
  std::uint64_t batch_particles = 1 << 20;
  std::FILE* progress = nullptr;
};

struct CountGrid {
  int level = 0;  // relative to the base cell
  int base_level = 0;
  std::uint64_t base_code = 0;
  std::vector<std::uint32_t> counts;  // 8^level, by Morton code at `level` within the base cell
};

CountGrid count_pass(formats::SnapshotReader& input, const RootCube& cube,
                     const CountConfig& config);

struct Chunk {
  int level = 0;
  std::uint64_t code = 0;
  std::uint64_t count = 0;
};

// Top-down over the grid's pyramid: a cell becomes a chunk when it holds at most max_chunk
// particles or is a grid cell; empty cells are dropped. Chunks come ordered by key range, with
// absolute levels and codes.
std::vector<Chunk> make_chunks(const CountGrid& grid, std::uint64_t max_chunk);

}  // namespace sphstream::preprocess
