// Counter-based random numbers for the generators: the value for (seed, stream, index) is a pure
// function, so particles can be sampled in parallel, in any order or in separate ranges (a later
// out-of-core generator produces [first, first + n) alone) and the output depends only on the
// seed, never on the thread count. The mixer is SplitMix64 (Steele, Lea & Flood 2014): the
// index-th output of a SplitMix64 sequence whose start is derived from (seed, stream).
#pragma once

#include <cstdint>

namespace sphstream::gen {

constexpr std::uint64_t kGoldenGamma = 0x9E3779B97F4A7C15ull;

constexpr std::uint64_t splitmix64_mix(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

class CounterRng {
 public:
  constexpr CounterRng(std::uint64_t seed, std::uint64_t stream)
      : key_(splitmix64_mix(seed * kGoldenGamma + splitmix64_mix(stream + kGoldenGamma))) {}

  constexpr std::uint64_t bits(std::uint64_t index) const {
    return splitmix64_mix(key_ + (index + 1) * kGoldenGamma);
  }
  // Uniform in the open interval (0, 1): 53 random bits, centred in their cell.
  constexpr double uniform(std::uint64_t index) const {
    return (static_cast<double>(bits(index) >> 11) + 0.5) * 0x1p-53;
  }

 private:
  std::uint64_t key_;
};

}  // namespace sphstream::gen
