// Scan, counting pass and chunking.
#include "preprocess/count_pass.h"

#include <algorithm>
#include <limits>
#include <stdexcept>

namespace sphstream::preprocess {

ChunkLayout ChunkLayout::of(const formats::ParticleBatch& b) {
  ChunkLayout l;
  l.density = b.has_density();
  for (const auto& [name, column] : b.fields) l.fields.push_back(name);
  return l;
}

InputSummary scan_input(formats::SnapshotReader& input, const ScanConfig& config) {
  InputSummary s;
  s.count = input.info().count;
  s.lo.fill(std::numeric_limits<double>::infinity());
  s.hi.fill(-std::numeric_limits<double>::infinity());
  Progress progress(config.progress, "scan", s.count);
  for (std::uint64_t first = 0; first < s.count; first += config.batch_particles) {
    const std::uint64_t n = std::min<std::uint64_t>(config.batch_particles, s.count - first);
    formats::ParticleBatch b = input.read(first, n);
    if (first == 0) s.layout = ChunkLayout::of(b);
    const std::vector<double>* axes[3] = {&b.x, &b.y, &b.z};
    for (int a = 0; a < 3; ++a)
      for (double v : *axes[a]) {
        s.lo[a] = std::min(s.lo[a], v);
        s.hi[a] = std::max(s.hi[a], v);
      }
    for (double m : b.mass) s.total_mass += m;
    progress.advance(n);
  }
  if (s.count == 0) throw std::invalid_argument("the input holds no particles of that type");
  return s;
}

CountGrid count_pass(formats::SnapshotReader& input, const RootCube& cube,
                     const CountConfig& config) {
  CountGrid g;
  g.level = config.grid_level;
  g.base_level = config.base_level;
  g.base_code = config.base_code;
  g.counts.assign(std::size_t(1) << (3 * g.level), 0);
  const std::uint64_t count = input.info().count;
  const int shift = 3 * (kKeyLevels - g.base_level - g.level);
  const std::uint64_t base = g.base_code << (3 * g.level);
  Progress progress(config.progress, "count", count);
  for (std::uint64_t first = 0; first < count; first += config.batch_particles) {
    const std::uint64_t n = std::min<std::uint64_t>(config.batch_particles, count - first);
    formats::ParticleBatch b = input.read(first, n);
    for (std::size_t i = 0; i < b.size(); ++i) {
      const std::uint64_t cell = (morton_key(cube, b.x[i], b.y[i], b.z[i]) >> shift) - base;
      if (cell >= g.counts.size()) throw std::logic_error("particle outside the counted cell");
      ++g.counts[cell];
    }
    progress.advance(n);
  }
  return g;
}

namespace {

void chunk_cell(const std::vector<std::vector<std::uint64_t>>& pyramid, int level,
                std::uint64_t code, std::uint64_t max_chunk, std::vector<Chunk>& out) {
  const std::uint64_t c = pyramid[level][code];
  if (c == 0) return;
  if (c <= max_chunk || level + 1 == static_cast<int>(pyramid.size())) {
    out.push_back({level, code, c});
    return;
  }
  for (int o = 0; o < 8; ++o) chunk_cell(pyramid, level + 1, code * 8 + o, max_chunk, out);
}

}  // namespace

std::vector<Chunk> make_chunks(const CountGrid& grid, std::uint64_t max_chunk) {
  // pyramid[L] holds the counts at level L, 0..grid.level.
  std::vector<std::vector<std::uint64_t>> pyramid(grid.level + 1);
  pyramid[grid.level].assign(grid.counts.begin(), grid.counts.end());
  for (int l = grid.level - 1; l >= 0; --l) {
    pyramid[l].assign(std::size_t(1) << (3 * l), 0);
    for (std::size_t k = 0; k < pyramid[l + 1].size(); ++k) pyramid[l][k >> 3] += pyramid[l + 1][k];
  }
  std::vector<Chunk> chunks;
  chunk_cell(pyramid, 0, 0, max_chunk, chunks);
  for (Chunk& c : chunks) {
    c.code |= grid.base_code << (3 * c.level);
    c.level += grid.base_level;
  }
  return chunks;
}

}  // namespace sphstream::preprocess
