// AtomicFile: write to "<path>.tmp-<pid>", fsync, rename onto <path> on commit(). Destroyed
// without commit() (an exception, a failed write), it removes the temporary, so nothing
// half-written is ever left at the output path.
#pragma once

#include <string>

namespace sphstream::formats {

// How a writer puts its file in place. Atomic: through an AtomicFile of its own. InPlace: `path`
// is written as it is, for a caller that stages it already (`sphstream render` commits all its
// outputs together; staging each twice cost an fsync and a rename more per file).
enum class FileWrite { Atomic, InPlace };

class AtomicFile {
 public:
  explicit AtomicFile(std::string path);
  // InPlace: temp_path() is `path` itself, and commit() and the destructor leave it alone.
  AtomicFile(std::string path, FileWrite how);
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
