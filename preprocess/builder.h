// build_store(): the whole conversion, as PotreeConverter 2.0's passes — scan (bounds, mass),
// count onto a coarse grid, chunk the grid to the memory budget, distribute particles into chunk
// files, build every chunk's octree and LOD in parallel (TBB), then the levels above the chunks,
// and write the node table. A chunk much denser than planned (a grid cell holding more than the
// budget allows) goes through count / chunk / distribute again, inside its own cell. When the input
// fits the budget it is built in memory instead (same tree rule, so the same store).
//
// Memory: the MemoryBudget starts from --memory minus what the process already holds (VmRSS)
// minus a 5 % allowance for allocator overhead; every pass acquires its bytes from it.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>

#include "formats/snapshot_reader.h"
#include "formats/store_layout.h"
#include "preprocess/tree_build.h"

namespace sphstream::preprocess {

struct PreprocessConfig {
  std::uint64_t memory = 2ull << 30;  // bytes, for the whole process
  TreeConfig tree;                    // tree.merge.kernel_variance is set from `kernel`
  std::string kernel = "m4";          // "m4" | "wendland2"
  int zstd_level = 3;
  bool lossless = false;                  // every column float64 (see StoreWriter)
  int grid_level = 7;                     // the counting grid at most 2^grid_level per axis (128³)
  bool force_chunked = false;             // the out-of-core path even when the input fits (tests)
  std::uint64_t max_chunk_particles = 0;  // cap on the chunk size below the budget's (0: none)
  std::FILE* progress = nullptr;
  formats::Provenance provenance;  // copied into the header; `created` is filled in if empty
};

struct PreprocessStats {
  std::uint64_t particles = 0, nodes = 0;
  std::uint64_t chunks = 0;       // 0: built in memory
  std::uint64_t split_again = 0;  // chunks too dense for the budget, split by a further round
  std::uint32_t depth = 0;        // deepest level (root = 0)
  std::uint64_t store_bytes = 0, payload_bytes = 0, raw_bytes = 0;
  std::uint64_t input_particle_bytes = 0;  // decoded particle data per input pass
  double seconds = 0;
  std::uint64_t budget_bytes = 0, budget_peak = 0, overcommitted = 0;
  std::uint64_t peak_rss = 0;  // VmHWM at the end
};

PreprocessStats build_store(formats::SnapshotReader& input, const std::string& store_path,
                            const PreprocessConfig& config);

}  // namespace sphstream::preprocess
