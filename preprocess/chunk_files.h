// Chunk files: the particles of one chunk on disk between the distribution pass and the tree
// build. A file is headerless rows of float64 in the column order of ChunkLayout (x y z h m
// [rho] fields…), appended in input order. The directory lives beside the output,
// "<STORE>.chunks-<pid>", and is removed on success, on failure (RAII) and by the next run
// (remove_stale_temporaries).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "formats/particle_batch.h"
#include "preprocess/count_pass.h"
#include "preprocess/lod_merge.h"
#include "preprocess/memory_budget.h"

namespace sphstream::preprocess {

class ChunkDirectory {
 public:
  explicit ChunkDirectory(const std::string& store_path);
  // A subdirectory for re-splitting chunk `chunk` of `parent`.
  ChunkDirectory(const ChunkDirectory& parent, std::size_t chunk);
  ~ChunkDirectory();  // removes the directory and everything in it
  ChunkDirectory(const ChunkDirectory&) = delete;
  ChunkDirectory& operator=(const ChunkDirectory&) = delete;
  std::string file(std::size_t chunk) const;       // the chunk's particles
  std::string root_file(std::size_t chunk) const;  // its root's representatives
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

// A chunk file as an input, so that an oversized chunk can go through the passes again.
class ChunkFileSource : public formats::SnapshotReader {
 public:
  ChunkFileSource(std::string path, std::uint64_t count, ChunkLayout layout);
  ~ChunkFileSource() override;
  ChunkFileSource(const ChunkFileSource&) = delete;
  ChunkFileSource& operator=(const ChunkFileSource&) = delete;
  const formats::SnapshotInfo& info() const override { return info_; }
  formats::ParticleBatch read(std::uint64_t first, std::uint64_t n) override;

 private:
  int fd_ = -1;
  ChunkLayout layout_;
  formats::SnapshotInfo info_;
};

// Removes "<STORE>.chunks-<pid>" directories and "<STORE>.tmp-<pid>" files left by runs whose
// process no longer exists. Returns how many entries it removed.
int remove_stale_temporaries(const std::string& store_path);

struct DistributeConfig {
  std::uint64_t batch_particles = 1 << 20;
  std::uint64_t buffer_bytes = 64 << 20;  // all chunk buffers together
  std::FILE* progress = nullptr;
};

// Reads the input once and appends every particle to its chunk's file.
void distribute_pass(formats::SnapshotReader& input, const RootCube& cube,
                     const std::vector<Chunk>& chunks, const ChunkLayout& layout,
                     const ChunkDirectory& dir, const DistributeConfig& config);

// The particles of one chunk file (count rows), as a batch; the file is removed after reading.
formats::ParticleBatch read_chunk_file(const std::string& path, std::uint64_t count,
                                       const ChunkLayout& layout);

// A chunk root's representatives, spilled between the chunk builds and the levels above them
// (rows of the layout's columns plus the spread S); read_node_particles removes the file.
void write_node_particles(const std::string& path, const NodeParticles& np,
                          const ChunkLayout& layout);
NodeParticles read_node_particles(const std::string& path, std::uint64_t count,
                                  const ChunkLayout& layout);

}  // namespace sphstream::preprocess
