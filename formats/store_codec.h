// Column frames of the LOD store: values of one attribute of one node, encoded (quantised
// positions, float32 or float64, byte-shuffled) and compressed as one zstd frame. The byte
// layouts are specified in STORE_FORMAT.md ("Payload").
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "formats/store_layout.h"

namespace sphstream::formats {

struct EncodedFrame {
  std::vector<unsigned char> bytes;  // one zstd frame
  std::uint64_t raw_size = 0;        // bytes after decompression
  ColumnEncoding encoding = ColumnEncoding::F64;
  std::uint32_t bits = 0;  // Q32 only
};

// Positions of n particles whose per-axis ranges are `ranges[0..2]` (the node's tight x, y, z
// min/max). Q32 with the fewest bits k (1..32, the same for all axes) whose quantisation error,
// half a step (max - min)/(2^k - 1), is at most kPositionErrorPerH * h_min on every axis; F64
// (exact) when even k = 32 does not reach that.
EncodedFrame encode_positions(const double* x, const double* y, const double* z, std::size_t n,
                              const ValueRange* ranges, double h_min, int zstd_level);
// F32 when every value is 0 or a normal float32 magnitude (relative error <= 2^-24), else F64;
// F64 too for integer-valued columns that float32 would not hold exactly (IDs above 2^24).
EncodedFrame encode_scalars(const double* v, std::size_t n, int zstd_level, bool force_f64 = false);

// Decoding; throws std::runtime_error when the frame does not decompress to exactly the size the
// encoding and n imply.
void decode_positions(const unsigned char* frame, std::size_t size, ColumnEncoding encoding,
                      std::uint32_t bits, std::size_t n, const ValueRange* ranges, double* x,
                      double* y, double* z);
void decode_scalars(const unsigned char* frame, std::size_t size, ColumnEncoding encoding,
                    std::size_t n, double* v);

}  // namespace sphstream::formats
