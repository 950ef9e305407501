// Frame encoding: positions quantised to uint32 relative to the node's tight ranges (or float64),
// scalars float32 (or float64 where float32 would lose more than 2^-24 relative), all arrays
// byte-shuffled (byte plane b of all elements, then plane b+1) before zstd.
#include "formats/store_codec.h"

#include <zstd.h>

#include <cfloat>
#include <cmath>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>

namespace sphstream::formats {
namespace {

struct CCtxDeleter {
  void operator()(ZSTD_CCtx* c) const { ZSTD_freeCCtx(c); }
};
struct DCtxDeleter {
  void operator()(ZSTD_DCtx* c) const { ZSTD_freeDCtx(c); }
};

// Shuffles `n` elements of `size` bytes from `in` and compresses them.
EncodedFrame compress_shuffled(const unsigned char* in, std::size_t n, std::size_t size,
                               ColumnEncoding encoding, int level) {
  thread_local std::unique_ptr<ZSTD_CCtx, CCtxDeleter> cctx(ZSTD_createCCtx());
  std::vector<unsigned char> shuffled(n * size);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t b = 0; b < size; ++b) shuffled[b * n + i] = in[i * size + b];
  EncodedFrame f;
  f.raw_size = shuffled.size();
  f.encoding = encoding;
  f.bytes.resize(ZSTD_compressBound(shuffled.size()));
  const std::size_t got = ZSTD_compressCCtx(cctx.get(), f.bytes.data(), f.bytes.size(),
                                            shuffled.data(), shuffled.size(), level);
  if (ZSTD_isError(got)) throw std::runtime_error(std::string("zstd: ") + ZSTD_getErrorName(got));
  f.bytes.resize(got);
  return f;
}

// Decompresses a frame that must hold exactly n elements of `size` bytes and unshuffles them.
std::vector<unsigned char> decompress_unshuffled(const unsigned char* frame, std::size_t bytes,
                                                 std::size_t n, std::size_t size) {
  thread_local std::unique_ptr<ZSTD_DCtx, DCtxDeleter> dctx(ZSTD_createDCtx());
  const std::size_t want = n * size;
  const unsigned long long declared = ZSTD_getFrameContentSize(frame, bytes);
  if (declared != want)
    throw std::runtime_error("frame declares " + std::to_string(declared) + " bytes, expected " +
                             std::to_string(want));
  std::vector<unsigned char> shuffled(want);
  const std::size_t got = ZSTD_decompressDCtx(dctx.get(), shuffled.data(), want, frame, bytes);
  if (ZSTD_isError(got)) throw std::runtime_error(std::string("zstd: ") + ZSTD_getErrorName(got));
  if (got != want)
    throw std::runtime_error("frame decompressed to " + std::to_string(got) + " bytes, expected " +
                             std::to_string(want));
  std::vector<unsigned char> out(want);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t b = 0; b < size; ++b) out[i * size + b] = shuffled[b * n + i];
  return out;
}

double q_step(const ValueRange& r, std::uint32_t bits) {
  return (r.max - r.min) / (std::ldexp(1.0, static_cast<int>(bits)) - 1.0);
}

}  // namespace

EncodedFrame encode_positions(const double* x, const double* y, const double* z, std::size_t n,
                              const ValueRange* ranges, double h_min, int zstd_level) {
  const double* axes[3] = {x, y, z};
  std::uint32_t bits = 1;
  auto enough = [&](std::uint32_t k) {
    for (int a = 0; a < 3; ++a)
      if (!(0.5 * q_step(ranges[a], k) <= kPositionErrorPerH * h_min)) return false;
    return true;
  };
  while (bits <= 32 && !enough(bits)) ++bits;
  if (bits > 32) {
    std::vector<double> planes(3 * n);
    for (int a = 0; a < 3; ++a) std::memcpy(&planes[a * n], axes[a], n * sizeof(double));
    return compress_shuffled(reinterpret_cast<const unsigned char*>(planes.data()), 3 * n, 8,
                             ColumnEncoding::F64, zstd_level);
  }
  const double top = std::ldexp(1.0, static_cast<int>(bits)) - 1.0;
  std::vector<std::uint32_t> q(3 * n);
  for (int a = 0; a < 3; ++a) {
    const double step = q_step(ranges[a], bits);
    for (std::size_t i = 0; i < n; ++i) {
      const double t = step > 0 ? std::nearbyint((axes[a][i] - ranges[a].min) / step) : 0.0;
      q[a * n + i] = static_cast<std::uint32_t>(std::fmin(std::fmax(t, 0.0), top));
    }
  }
  EncodedFrame f = compress_shuffled(reinterpret_cast<const unsigned char*>(q.data()), 3 * n, 4,
                                     ColumnEncoding::Q32, zstd_level);
  f.bits = bits;
  return f;
}

EncodedFrame encode_scalars(const double* v, std::size_t n, int zstd_level, bool force_f64) {
  bool fits = !force_f64, integers = true, exact = true;
  for (std::size_t i = 0; i < n && fits; ++i) {
    const double a = std::fabs(v[i]);
    fits = a == 0.0 || (a >= FLT_MIN && a <= FLT_MAX);
    integers = integers && a == std::floor(a);
    exact = exact && double(float(v[i])) == v[i];
  }
  fits = fits && (exact || !integers);
  if (!fits)
    return compress_shuffled(reinterpret_cast<const unsigned char*>(v), n, 8, ColumnEncoding::F64,
                             zstd_level);
  std::vector<float> f(v, v + n);
  return compress_shuffled(reinterpret_cast<const unsigned char*>(f.data()), n, 4,
                           ColumnEncoding::F32, zstd_level);
}

void decode_positions(const unsigned char* frame, std::size_t size, ColumnEncoding encoding,
                      std::uint32_t bits, std::size_t n, const ValueRange* ranges, double* x,
                      double* y, double* z) {
  double* axes[3] = {x, y, z};
  if (encoding == ColumnEncoding::F64) {
    const auto raw = decompress_unshuffled(frame, size, 3 * n, 8);
    for (int a = 0; a < 3; ++a) std::memcpy(axes[a], raw.data() + a * n * 8, n * 8);
    return;
  }
  if (encoding != ColumnEncoding::Q32)
    throw std::runtime_error("unknown position encoding " +
                             std::to_string(static_cast<unsigned>(encoding)));
  if (bits < 1 || bits > 32)
    throw std::runtime_error("bad quantisation bits " + std::to_string(bits));
  const auto raw = decompress_unshuffled(frame, size, 3 * n, 4);
  for (int a = 0; a < 3; ++a) {
    const double step = q_step(ranges[a], bits);
    for (std::size_t i = 0; i < n; ++i) {
      std::uint32_t q;
      std::memcpy(&q, raw.data() + (a * n + i) * 4, 4);
      axes[a][i] = ranges[a].min + static_cast<double>(q) * step;
    }
  }
}

void decode_scalars(const unsigned char* frame, std::size_t size, ColumnEncoding encoding,
                    std::size_t n, double* v) {
  if (encoding == ColumnEncoding::F64) {
    const auto raw = decompress_unshuffled(frame, size, n, 8);
    std::memcpy(v, raw.data(), n * 8);
  } else if (encoding == ColumnEncoding::F32) {
    const auto raw = decompress_unshuffled(frame, size, n, 4);
    for (std::size_t i = 0; i < n; ++i) {
      float f;
      std::memcpy(&f, raw.data() + i * 4, 4);
      v[i] = f;
    }
  } else {
    throw std::runtime_error("unknown scalar encoding " +
                             std::to_string(static_cast<unsigned>(encoding)));
  }
}

}  // namespace sphstream::formats
