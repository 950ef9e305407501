// OutputGuard: no command writes over one of its own inputs, nor over a file that is not of the
// kind it writes unless asked (--force). Files are compared by identity (device and inode), not by
// name, so `-o ./snap.hdf5`, a hard link or a symlink to an input is caught as well.
#pragma once

#include <sys/types.h>
#include <string>
#include <utility>
#include <vector>

namespace sphstream::formats {

enum class OutputKind { Png, Npy, Json, Store, Snapshot, Video };

class OutputGuard {
 public:
  OutputGuard(const std::vector<std::string>& inputs, bool force);
  // Throws std::invalid_argument naming `option` and `path` when `path` is one of the inputs or
  // an output claimed before, or (without force) an existing non-empty file not of `kind`.
  void claim(const std::string& option, const std::string& path, OutputKind kind);

 private:
  struct Identity {
    dev_t dev;
    ino_t ino;
    bool operator==(const Identity&) const = default;
  };
  std::vector<std::pair<Identity, std::string>> inputs_;
  std::vector<std::string> outputs_;  // absolute, normalised: they may not exist yet
  bool force_;
};

}  // namespace sphstream::formats
