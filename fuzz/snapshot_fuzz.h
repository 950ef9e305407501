// The body the three snapshot fuzz targets share: open, then read every particle in batches
// (as preprocess does), so a header declaring 2^30 particles costs no more than its real rows.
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
  } catch (const std::exception& e) {
    expect_named(e, name);
  }
}

}  // namespace sphstream::fuzz
