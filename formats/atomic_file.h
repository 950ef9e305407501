// AtomicFile: write to "<path>.tmp-<pid>", fsync, rename onto <path> on commit(). Destroyed
// without commit() (an exception, a failed write), it removes the temporary, so nothing
// half-written is ever left at the output path.
#pragma once

#include <string>

namespace sphstream::formats {

class AtomicFile {
 public:
  explicit AtomicFile(std::string path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  const std::string& temp_path() const { return temp_; }  // write here
  const std::string& path() const { return path_; }
  void commit();  // fsync the temporary and rename it onto path(); throws on failure

 private:
  std::string path_, temp_;
  bool committed_ = false;
};

}  // namespace sphstream::formats
