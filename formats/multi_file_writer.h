// MultiFileWriter: what every streaming SnapshotWriter shares — splitting the promised
// total_count particles over options.files files (snapshot_file_count), handing each file its
// rows slice by slice, one file open at a time, and committing all files atomically on close().
// A format supplies four hooks; rows are addressed within the current file by in_file().
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "formats/atomic_file.h"
#include "formats/snapshot_writer.h"

namespace sphstream::formats {

class MultiFileWriter : public SnapshotWriter {
 public:
  void append(const ParticleBatch& batch) final;
  void close() final;
  const std::vector<std::string>& paths() const final { return paths_; }

 protected:
  MultiFileWriter(const std::string& path, const SnapshotWriteOptions& options);

  // Throws std::invalid_argument when `batch` lacks a promised column; before anything is written.
  virtual void check_batch(const ParticleBatch& batch) = 0;
  // Creates file `index` at current_temp() with room for file_count() particles.
  virtual void begin_file(int index) = 0;
  // Particles [first, first + n) of `batch` into rows [in_file(), in_file() + n).
  virtual void write_slice(const ParticleBatch& batch, std::size_t first, std::size_t n) = 0;
  // Flushes and closes the current file (it is committed with the others in close()).
  virtual void end_file() = 0;

  const SnapshotWriteOptions& options() const { return options_; }
  const std::string& current_temp() const { return atomic_.back()->temp_path(); }
  std::uint64_t file_count() const { return file_count_; }  // particles in the current file
  std::uint64_t in_file() const { return in_file_; }        // rows already in the current file
  std::uint64_t written() const { return written_; }        // rows already in all files

 private:
  SnapshotWriteOptions options_;
  std::vector<std::string> paths_;
  // Base members outlive the derived class's, so a format's open handles are closed before
  // these AtomicFiles remove uncommitted temporaries.
  std::vector<std::unique_ptr<AtomicFile>> atomic_;
  bool file_open_ = false;
  int next_file_ = 0;
  std::uint64_t file_count_ = 0, in_file_ = 0, written_ = 0;
};

}  // namespace sphstream::formats
