// StoreWriter: creates a LOD store file (STORE_FORMAT.md) atomically. Node payloads are appended
// as they are produced, from any thread and in any order; finish() writes the JSON header, the
// node table (in its final order) and finally the preamble, then fsyncs and renames the temporary
// onto the path. Destroyed without finish(), it leaves nothing at the path (AtomicFile).
#pragma once

#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

#include "formats/atomic_file.h"
#include "formats/particle_batch.h"
#include "formats/store_layout.h"

namespace sphstream::formats {

class StoreWriter {
 public:
  // `columns[0]` must be the position column; the others name ParticleBatch columns.
  // lossless: every frame float64 (positions too), for exact archives and tests.
  StoreWriter(const std::string& path, std::vector<ColumnSchema> columns, int zstd_level = 3,
              bool lossless = false);
  ~StoreWriter();
  StoreWriter(const StoreWriter&) = delete;
  StoreWriter& operator=(const StoreWriter&) = delete;

  // Encodes and appends one frame per column of `particles` (which must carry every schema
  // column) and fills rec.count, rec.columns and rec.ranges. Thread-safe.
  void write_node(const ParticleBatch& particles, NodeRecord& rec);
  // `nodes` in table order with parent/first_child set; header.columns is replaced by the
  // writer's schema. Commits the file.
  void finish(StoreHeader header, const std::vector<NodeRecord>& nodes);

  const std::vector<ColumnSchema>& columns() const { return columns_; }
  std::uint64_t payload_bytes() const { return offset_ - kPreambleSize; }
  std::uint64_t raw_bytes() const { return raw_bytes_; }  // Σ decompressed frame sizes
  const std::string& path() const { return file_.path(); }

 private:
  void append(const std::vector<unsigned char>& bytes, ColumnRef& ref);

  AtomicFile file_;
  int fd_ = -1;
  std::vector<ColumnSchema> columns_;
  int level_;
  bool lossless_;
  std::mutex mutex_;
  std::uint64_t offset_ = kPreambleSize;
  std::uint64_t raw_bytes_ = 0;
};

// The schema for a batch's columns: position, SmoothingLength, Masses, Density (if present),
// then every field in name order.
std::vector<ColumnSchema> schema_for(const ParticleBatch& batch);

}  // namespace sphstream::formats
