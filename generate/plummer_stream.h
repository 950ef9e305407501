// Out-of-core Plummer generation: the sample of make_plummer(), produced block by block and
// appended to a SnapshotWriter, so `generate plummer --n 1000000000 --files 64` needs memory
// for two blocks rather than for the snapshot. h and density come from the analytic profile
// (fill_analytic_h_and_density in plummer.h): a kNN search would need every particle at once.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>

#include "formats/snapshot_writer.h"
#include "generate/plummer.h"

namespace sphstream::gen {

struct PlummerStreamOptions {
  std::size_t block = std::size_t{1} << 20;  // particles per appended batch
  // Called after each block is appended, with the particles written so far.
  std::function<void(std::uint64_t written)> progress;
};

// The SnapshotWriteOptions a writer for stream_plummer(options) needs (total_count, density,
// the InternalEnergy column), on top of `base` (format, files, precision).
formats::SnapshotWriteOptions plummer_stream_write_options(const PlummerOptions& options,
                                                           formats::SnapshotWriteOptions base);

// Appends particles [0, options.n) to `writer` (which the caller closes). Block k+1 is sampled
// on the TBB pool while block k is written, so generation hides behind the file writes.
void stream_plummer(const PlummerOptions& options, formats::SnapshotWriter& writer,
                    const PlummerStreamOptions& stream = {});

}  // namespace sphstream::gen
