// Deterministic particle sets: a counter-based hash (splitmix64) of (seed, index, draw) gives
// each particle's random numbers, so any range is reproducible independently.
#include "particles_fixture.h"

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <numbers>

namespace sphstream::test {
namespace {

std::uint64_t splitmix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// Uniform in (0, 1).
double uniform(std::uint64_t seed, std::uint64_t i, int draw) {
  const std::uint64_t r = splitmix(splitmix(seed * 0x100000001B3ull + i) + std::uint64_t(draw));
  return (double(r >> 11) + 0.5) / 9007199254740992.0;
}

}  // namespace

formats::ParticleBatch make_particles(const ParticleSetOptions& o, std::uint64_t first,
                                      std::uint64_t count) {
  formats::ParticleBatch b;
  b.x.resize(count);
  b.y.resize(count);
  b.z.resize(count);
  b.h.resize(count);
  b.mass.resize(count);
  if (o.density) b.density.resize(count);
  if (o.fields) {
    b.fields["InternalEnergy"].resize(count);
    b.fields["Velocities.x"].resize(count);
    b.fields["ParticleIDs"].resize(count);
  }
  // Three clumps of different widths and a uniform background in [0, 1]³.
  constexpr double centres[3][3] = {{0.3, 0.3, 0.3}, {0.7, 0.6, 0.4}, {0.5, 0.8, 0.75}};
  constexpr double widths[3] = {0.02, 0.05, 0.1};
  for (std::uint64_t k = 0; k < count; ++k) {
    const std::uint64_t i = first + k;
    const double pick = uniform(o.seed, i, 0);
    double p[3];
    double h;
    if (pick < 0.25) {
      for (int a = 0; a < 3; ++a) p[a] = uniform(o.seed, i, 1 + a);
      h = 0.02 + 0.03 * uniform(o.seed, i, 4);
    } else {
      const int c = pick < 0.55 ? 0 : (pick < 0.8 ? 1 : 2);
      for (int a = 0; a < 3; ++a) {
        // Box-Muller from two uniforms per axis.
        const double u1 = uniform(o.seed, i, 1 + 2 * a), u2 = uniform(o.seed, i, 2 + 2 * a);
        p[a] = centres[c][a] +
               widths[c] * std::sqrt(-2 * std::log(u1)) * std::cos(2 * std::numbers::pi * u2);
      }
      h = widths[c] * (0.02 + 0.2 * uniform(o.seed, i, 8));
    }
    b.x[k] = p[0] + o.offset;
    b.y[k] = p[1] + o.offset;
    b.z[k] = p[2] + o.offset;
    b.h[k] = h;
    b.mass[k] = 1e-5 * (0.5 + uniform(o.seed, i, 9));
    if (o.density) b.density[k] = b.mass[k] / (h * h * h) * (0.8 + 0.4 * uniform(o.seed, i, 10));
    if (o.fields) {
      b.fields["InternalEnergy"][k] = 10 + 90 * uniform(o.seed, i, 11);
      b.fields["Velocities.x"][k] = 200 * (uniform(o.seed, i, 12) - 0.5);
      b.fields["ParticleIDs"][k] = double(i);
    }
  }
  return b;
}

GeneratedSource::GeneratedSource(ParticleSetOptions o) : options_(o) {
  info_.files = {"<generated>"};
  info_.format = "generated";
  info_.hsml_convention = "h as generated (support radius 2h)";
  info_.count = o.n;
}

ScratchDir::ScratchDir() {
  path_ = (std::filesystem::temp_directory_path() /
           ("sphstream-pp-" + std::to_string(::getpid()) + "-" +
            std::to_string(reinterpret_cast<std::uintptr_t>(this))))
              .string();
  std::filesystem::create_directories(path_);
}

ScratchDir::~ScratchDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

}  // namespace sphstream::test
