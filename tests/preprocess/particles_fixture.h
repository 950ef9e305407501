// Particle sets for the preprocess tests, with fixed seeds: clustered (Gaussian clumps on a
// uniform background) so that the octree is uneven, smoothing lengths spanning ~10², positive
// density, and extra fields including "ParticleIDs" (the index, exact in float32 for n < 2^24)
// so that stored leaves can be matched to the input.
#pragma once

#include <cstdint>
#include <string>

#include "formats/particle_batch.h"
#include "formats/snapshot_reader.h"

namespace sphstream::test {

struct ParticleSetOptions {
  std::uint64_t n = 20000;
  std::uint64_t seed = 7;
  double offset = 0.0;  // added to every coordinate (the 1e9 stiff case)
  bool density = true;
  bool fields = true;  // InternalEnergy, Velocities.x, ParticleIDs
};

// Particle i depends only on (seed, i): any range can be produced on its own.
formats::ParticleBatch make_particles(const ParticleSetOptions& o, std::uint64_t first,
                                      std::uint64_t count);
inline formats::ParticleBatch make_particles(const ParticleSetOptions& o) {
  return make_particles(o, 0, o.n);
}

// A SnapshotReader that computes particles on demand: inputs far larger than memory.
class GeneratedSource : public formats::SnapshotReader {
 public:
  explicit GeneratedSource(ParticleSetOptions o);
  const formats::SnapshotInfo& info() const override { return info_; }
  formats::ParticleBatch read(std::uint64_t first, std::uint64_t n) override {
    return make_particles(options_, first, n);
  }

 private:
  ParticleSetOptions options_;
  formats::SnapshotInfo info_;
};

// A fresh directory under /tmp, removed with its content.
class ScratchDir {
 public:
  ScratchDir();
  ~ScratchDir();
  std::string file(const std::string& name) const { return path_ + "/" + name; }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

}  // namespace sphstream::test
