#include "formats/multi_file_writer.h"

#include <algorithm>
#include <stdexcept>

namespace sphstream::formats {

MultiFileWriter::MultiFileWriter(const std::string& path, const SnapshotWriteOptions& options)
    : options_(options), paths_(snapshot_file_paths(path, options.files)) {
  if (options.total_count < static_cast<std::uint64_t>(options.files))
    throw std::invalid_argument(path + ": " + std::to_string(options.files) + " files for " +
                                std::to_string(options.total_count) + " particles");
}

void MultiFileWriter::append(const ParticleBatch& batch) {
  check_batch(batch);
  if (written_ + batch.size() > options_.total_count)
    throw std::invalid_argument(paths_[0] + ": append() past the " +
                                std::to_string(options_.total_count) + " particles promised");
  std::size_t done = 0;
  while (done < batch.size()) {
    if (!file_open_) {
      const int index = next_file_++;
      in_file_ = 0;
      file_count_ = snapshot_file_count(options_.total_count, options_.files, index);
      atomic_.push_back(std::make_unique<AtomicFile>(paths_[index]));
      file_open_ = true;
      begin_file(index);
    }
    const std::size_t take = static_cast<std::size_t>(
        std::min<std::uint64_t>(file_count_ - in_file_, batch.size() - done));
    write_slice(batch, done, take);
    done += take;
    in_file_ += take;
    written_ += take;
    if (in_file_ == file_count_) {
      file_open_ = false;
      end_file();
    }
  }
}

void MultiFileWriter::close() {
  if (written_ != options_.total_count)
    throw std::invalid_argument(paths_[0] + ": close() after " + std::to_string(written_) + " of " +
                                std::to_string(options_.total_count) + " particles");
  for (auto& a : atomic_) a->commit();
}

}  // namespace sphstream::formats
