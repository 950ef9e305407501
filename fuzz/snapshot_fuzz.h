// The body the three snapshot fuzz targets share: open, then read every particle in batches
// (as preprocess does), so a header declaring 2^30 particles costs no more than its real rows,
// then map them (render's column frames read a snapshot so).
#pragma once

#include <algorithm>
#include <memory>

#include "formats/snapshot_reader.h"
#include "fuzz/fuzz_input.h"

namespace sphstream::fuzz {

template <class Open>
void read_whole_snapshot(const std::string& name, Open open) {
  try {
    formats::ReadOptions options;
    options.fields = {"*"};
    const std::unique_ptr<formats::SnapshotReader> reader = open(options);
    const std::uint64_t count = reader->info().count;
    // At most 64 batches: a mutated count can be huge while the rows are few.
    for (std::uint64_t first = 0, k = 0; first < count && k < 64; first += 4096, ++k)
      expect_valid(reader->read(first, std::min<std::uint64_t>(4096, count - first)));
    // Read where they lie, when the format allows: checked against HDF5's own reads, the
    // file's length and the readers' validation, so what comes back is valid or refused.
    if (const auto mapped = reader->map())
      for (const formats::ParticleColumns& part : mapped->parts) expect_valid(part);
  } catch (const std::exception& e) {
    expect_named(e, name);
  }
}

}  // namespace sphstream::fuzz
