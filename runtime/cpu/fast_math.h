// Float logarithm and exponential for the cpu backend's vectorised ray march (ray_packet.cpp).
// glibc's log and exp are calls, which stop GCC from vectorising the loop around them; these are
// inline polynomials that it vectorises, accurate to a few float ulp over the ranges the march
// uses (tests/cpu/fast_math_test.cpp measures them against double std::log and std::exp):
//   fast_log(x), x > 0 finite (subnormals included): log x = e ln 2 + log m, m ∈ [√½, √2), with
//     log m = 2 atanh(t), t = (m − 1)/(m + 1), |t| < 0.172, by its odd series to t⁹ (truncation
//     below 1e-9 relative). Absolute error ≲ 1e-7 + 6e-8·|log x|.
//   fast_exp(x), x ≤ 0: x = n ln 2 + r with ln 2 split in two (Cody–Waite, so r keeps its digits
//     for |x| up to 87), |r| ≤ ½ ln 2, e^r by Taylor to r⁷ (truncation 5e-9); 0 below −87.
//     Relative error ≲ 2e-7. Meant for x ≤ 0 (small x > 0 works too).
//   one_minus_exp_neg(τ) = 1 − e^{−τ}, τ ≥ 0, without cancellation: its series to τ⁸ below ½
//     (truncation 1.4e-8 relative), 1 − fast_exp(−τ) above, where 1 − e^{−τ} > 0.39 keeps the
//     cancellation to (0.61·2e-7 + 6e-8)/0.39 < 5e-7 relative.
#pragma once

#include <bit>
#include <cstdint>

namespace sphstream::runtime::cpu {

inline float fast_log(float x) {
  // Subnormals: scale into the normal range first (2^24), so the exponent field is right.
  const bool tiny = x < 1.17549435e-38f;
  const float xs = tiny ? x * 16777216.0f : x;
  const std::uint32_t bits = std::bit_cast<std::uint32_t>(xs);
  int e = int(bits >> 23) - 127;
  float m = std::bit_cast<float>((bits & 0x007fffffu) | 0x3f800000u);  // [1, 2)
  const bool high = m > 1.41421356f;
  m = high ? 0.5f * m : m;
  e = high ? e + 1 : e;
  const float t = (m - 1.0f) / (m + 1.0f), t2 = t * t;
  const float series =
      2.0f * t * (1.0f + t2 * (1.0f / 3 + t2 * (1.0f / 5 + t2 * (1.0f / 7 + t2 * (1.0f / 9)))));
  const float ef = float(tiny ? e - 24 : e);
  // ln 2 in two parts: e·ln2_hi is exact for |e| < 2^9, so the sum rounds once.
  return ef * 0.693145752f + (series + ef * 1.42860677e-6f);
}

inline float fast_exp(float x) {
  // Branch-free, so the loops around it vectorise: clamp, evaluate, then select 0 below −87.
  const float xc = x > -87.0f ? x : -87.0f;
  const float n = __builtin_floorf(xc * 1.44269504f + 0.5f);
  const float r = (xc - n * 0.693145752f) - n * 1.42860677e-6f;
  const float p =
      1.0f +
      r * (1.0f + r * (0.5f + r * (1.0f / 6 +
                                   r * (1.0f / 24 +
                                        r * (1.0f / 120 + r * (1.0f / 720 + r * (1.0f / 5040)))))));
  const std::uint32_t scale = std::uint32_t(int(n) + 127) << 23;  // 2^n, n ∈ [−125, 0] here
  return x > -87.0f ? p * std::bit_cast<float>(scale) : 0.0f;
}

inline float one_minus_exp_neg(float tau) {
  const float series =
      tau *
      (1.0f - tau * (1.0f / 2 -
                     tau * (1.0f / 6 -
                            tau * (1.0f / 24 -
                                   tau * (1.0f / 120 -
                                          tau * (1.0f / 720 -
                                                 tau * (1.0f / 5040 - tau * (1.0f / 40320))))))));
  return tau < 0.5f ? series : 1.0f - fast_exp(-tau);
}

}  // namespace sphstream::runtime::cpu
