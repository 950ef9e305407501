// Octree cells by integer coordinates: the root cube is split 2^21 times per axis; a particle's
// key is the Morton code (x bit lowest: octant = x + 2y + 4z) of its level-21 cell, and a cell at
// level L is the key prefix `code = key >> 3(21 - L)`. Every pass (counting grid, chunks, the
// per-chunk octree) derives cells from the same keys, so chunked and in-memory builds agree
// exactly.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

namespace sphstream::preprocess {

inline constexpr int kKeyLevels = 21;

struct RootCube {
  std::array<double, 3> lo{};
  double side = 1.0;
};

// The cube centred on the data bounds, side = largest extent enlarged by 1e-9 (so every particle
// falls strictly inside); a degenerate extent gets a positive side.
inline RootCube make_root_cube(const std::array<double, 3>& lo, const std::array<double, 3>& hi) {
  double ext = 0, mag = 0;
  for (int a = 0; a < 3; ++a) {
    ext = std::max(ext, hi[a] - lo[a]);
    mag = std::max({mag, std::fabs(lo[a]), std::fabs(hi[a])});
  }
  const double side = ext > 0 ? ext * (1 + 1e-9) + mag * 1e-15 : (mag > 0 ? mag * 1e-9 : 1.0);
  RootCube c;
  c.side = side;
  for (int a = 0; a < 3; ++a) c.lo[a] = 0.5 * (lo[a] + hi[a]) - 0.5 * side;
  return c;
}

inline std::uint64_t spread_bits(std::uint64_t v) {  // 21 bits -> every third bit
  v &= 0x1FFFFF;
  v = (v | v << 32) & 0x1F00000000FFFFull;
  v = (v | v << 16) & 0x1F0000FF0000FFull;
  v = (v | v << 8) & 0x100F00F00F00F00Full;
  v = (v | v << 4) & 0x10C30C30C30C30C3ull;
  v = (v | v << 2) & 0x1249249249249249ull;
  return v;
}

inline std::uint64_t morton_key(const RootCube& c, double x, double y, double z) {
  const double cells = double(1u << kKeyLevels);
  auto cell = [&](double v, int a) {
    const double t = std::floor((v - c.lo[a]) / c.side * cells);
    return static_cast<std::uint64_t>(std::clamp(t, 0.0, cells - 1));
  };
  return spread_bits(cell(x, 0)) | spread_bits(cell(y, 1)) << 1 | spread_bits(cell(z, 2)) << 2;
}

// The cell `code` of level `level`: its lower corner and side.
struct Cell {
  std::array<double, 3> lo{}, hi{};
  double side = 0;
};
inline Cell cell_bounds(const RootCube& c, int level, std::uint64_t code) {
  std::uint64_t i[3] = {0, 0, 0};
  for (int b = 0; b < level; ++b)
    for (int a = 0; a < 3; ++a) i[a] |= ((code >> (3 * b + a)) & 1u) << b;
  const double n = std::ldexp(1.0, level);
  Cell out;
  out.side = c.side / n;
  for (int a = 0; a < 3; ++a) {
    out.lo[a] = c.lo[a] + c.side * (double(i[a]) / n);
    out.hi[a] = c.lo[a] + c.side * (double(i[a] + 1) / n);
  }
  return out;
}

// Keys of the level-21 cells inside cell (level, code): [first, last).
inline std::uint64_t key_begin(int level, std::uint64_t code) {
  return code << (3 * (kKeyLevels - level));
}
inline std::uint64_t key_end(int level, std::uint64_t code) {
  return (code + 1) << (3 * (kKeyLevels - level));
}

}  // namespace sphstream::preprocess
