// The column splatter's kernel line integral f(b) (line_integral.h) as a function of s = b², by a
// polynomial per octave of s, for the vector loop of cpu_column.cpp.
//
// A table read per pixel is a gather, which GCC emulates with scalar loads (its generic tuning,
// for the slow gathers of older cores; hardware gathers measured slower still on this machine's
// EPYC): two per pixel, half the splatting's time. Eight polynomials instead, one per segment
//   seg 0: [2, 4), 1: [1, 2), …, 6: [1/32, 1/16) (octaves: seg = 1 − exponent of s), 7: [0, 1/32),
// of degree 6 in x ∈ [−1/2, 1/2) (x = s/2^{1−seg} − 3/2, the mantissa less 3/2; 32 s − 1/2 in the
// last), interpolating f at 7 Chebyshev nodes of each segment. A lane's coefficients come from
// eight-entry registers by a variable permute (vpermps in the AVX2 clone), not from memory.
// Octaves suit f: it is smooth in s except for an s² log s term at s = 0 (the kernels' odd powers
// of q), which the shrinking segments resolve. Measured against the double tables
// (tests/cpu/column_kernel_test.cpp): at most 5e-7 of f(0) for M4, as the float table's linear
// interpolation (1e-7) and float rounding.
#pragma once

#include <cstdint>
#include <cstring>

#include "runtime/core/line_integral.h"
#include "runtime/core/simd.h"

namespace sphstream::runtime::cpu {

// Values of these types are only passed between inlined functions (the vector clones of
// cpu_column.cpp, tests), so the ABI that GCC warns may differ between AVX and SSE code is never
// crossed.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wpsabi"
#endif
using v8f = float __attribute__((vector_size(32)));
using v8i = std::int32_t __attribute__((vector_size(32)));

struct OctaveFit {
  static constexpr int kSegments = 8, kDegree = 6;
  // coef[k][seg]: the coefficient of x^k in segment seg.
  v8f coef[kDegree + 1];

  explicit OctaveFit(const LineIntegralTable& table);

  // f at 8 values of s >= 0 (−0 included); 0 for s >= 4 and for NaN.
  SPHSTREAM_INLINE v8f eval(v8f s) const;
  float eval(float s) const;  // one lane of the same, for tests
};

SPHSTREAM_INLINE v8f OctaveFit::eval(v8f s) const {
#if defined(__clang__)
  // Clang has no variable-index vector shuffle; its builds (sanitizers, fuzzing) need not be fast.
  v8f out;
  for (int l = 0; l < 8; ++l) out[l] = eval(float(s[l]));
  return out;
#else
  const v8i bits = (v8i)s;  // a vector cast reinterprets the bits
  const v8i last = v8i{} + 7, first = v8i{};
  v8i seg = 128 - (bits >> 23);
  seg = seg > last ? last : seg;    // below 1/32 (0, −0 and subnormals too): the last segment
  seg = seg < first ? first : seg;  // s >= 4 and NaN: any segment, masked below
  const v8f mantissa = (v8f)((bits & 0x007fffff) | 0x3f800000);  // [1, 2)
  const v8f x = seg == last ? s * 32.0f - 0.5f : mantissa - 1.5f;
  v8f p = __builtin_shuffle(coef[kDegree], seg);
  for (int k = kDegree - 1; k >= 0; --k) p = p * x + __builtin_shuffle(coef[k], seg);
  return s < 4.0f ? p : v8f{};
#endif
}

// Unaligned loads and stores of 8 floats.
SPHSTREAM_INLINE v8f load8(const float* p) {
  v8f v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
SPHSTREAM_INLINE void store8(float* p, v8f v) { std::memcpy(p, &v, sizeof v); }

}  // namespace sphstream::runtime::cpu
