// FileMapping: a byte range of a file mapped read-only into memory, for columns read where they
// lie (snapshot_reader.h's SnapshotReader::map). Pages come from the page cache as they are
// touched: no fresh memory to clear and no copy, where reading a snapshot's columns into arrays
// faulted in 40 bytes a particle of new pages.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace sphstream::formats {

class FileMapping {
 public:
  // Bytes [offset, offset + size) of `path`. Throws InputError naming the file when it cannot be
  // opened or mapped, or is shorter than the range (a truncated file: touching a mapped page past
  // its end would kill the process). A file truncated later, while its pages are read, ends the
  // program with a line naming it and exit status 1 (a SIGBUS handler, installed with the first
  // mapping, that passes other bus errors on).
  FileMapping(const std::string& path, std::uint64_t offset, std::uint64_t size);
  ~FileMapping();
  FileMapping(const FileMapping&) = delete;
  FileMapping& operator=(const FileMapping&) = delete;
  const unsigned char* data() const { return data_; }  // byte `offset` of the file

 private:
  void* base_ = nullptr;  // page-aligned start of the mapping
  std::size_t length_ = 0;
  const unsigned char* data_ = nullptr;
  int slot_ = -1;  // where the bus-error handler finds it (file_mapping.cpp)
};

}  // namespace sphstream::formats
