// What every fuzz target holds its code under test to: bad input may only be refused as an
// exception whose message names the input (the user must learn which file is bad), and input
// that is accepted yields finite particle values. Anything else traps, so libFuzzer records the
// input as a crash; memory errors and undefined behaviour are ASan's and UBSan's to report.
#pragma once

#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <string>

#include "formats/particle_batch.h"
#include "formats/particle_columns.h"

namespace sphstream::fuzz {

// The fuzz input as a file on /dev/shm (memory-backed), for readers that take a path; removed
// on destruction.
class ScratchFile {
 public:
  ScratchFile(const char* name, const std::uint8_t* data, std::size_t size)
      : path_("/dev/shm/sphstream-fuzz-" + std::to_string(::getpid()) + "-" + name) {
    std::ofstream(path_, std::ios::binary | std::ios::trunc)
        .write(reinterpret_cast<const char*>(data), std::streamsize(size));
  }
  ~ScratchFile() { std::remove(path_.c_str()); }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

[[noreturn]] inline void fail(const char* what, const std::string& detail) {
  std::fprintf(stderr, "fuzz: %s: %s\n", what, detail.c_str());
  std::abort();
}

// A refusal must name the input.
inline void expect_named(const std::exception& e, const std::string& input) {
  if (std::string(e.what()).find(input) == std::string::npos)
    fail("error without the file name", e.what());
}

// Accepted particles are finite, with h, m (and rho when read) > 0: the readers' contract.
inline void expect_valid(const formats::ParticleBatch& b) {
  for (std::size_t i = 0; i < b.size(); ++i) {
    const bool ok = std::isfinite(b.x[i]) && std::isfinite(b.y[i]) && std::isfinite(b.z[i]) &&
                    std::isfinite(b.h[i]) && b.h[i] > 0 && std::isfinite(b.mass[i]) &&
                    b.mass[i] > 0 &&
                    (!b.has_density() || (std::isfinite(b.density[i]) && b.density[i] > 0));
    if (!ok) fail("invalid particle accepted", std::to_string(i));
  }
}

// The same for particles read where they lie (SnapshotReader::map): every mapped value is read,
// so a mapping that ran past its file would fault here.
inline void expect_valid(const formats::ParticleColumns& c) {
  for (std::size_t i = 0; i < c.size(); ++i) {
    const double h = c.h[i], m = c.mass[i];
    const bool ok = std::isfinite(c.x[i]) && std::isfinite(c.y[i]) && std::isfinite(c.z[i]) &&
                    std::isfinite(h) && h > 0 && std::isfinite(m) && m > 0;
    if (!ok) fail("invalid mapped particle accepted", std::to_string(i));
  }
}

}  // namespace sphstream::fuzz
