// Helpers for the end-to-end tests of the sphstream program: running it, and writing small GADGET
// HDF5 snapshots with the HDF5 C API directly (independent of the project's own writers).
#pragma once

#include <map>
#include <string>
#include <vector>

namespace sphstream::test {

struct CommandResult {
  int exit_code = -1;
  std::string out, err;
};

// Runs build/sphstream with `args` (already shell-quoted where needed).
CommandResult run_sphstream(const std::string& args);

// A fresh empty directory under the system temp dir, removed with its content on destruction.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  const std::string& path() const { return path_; }
  std::string file(const std::string& name) const { return path_ + "/" + name; }
  // Names of all entries (files) in the directory.
  std::vector<std::string> entries() const;

 private:
  std::string path_;
};

// A GADGET HDF5 snapshot of gas particles: `datasets` maps PartType0 dataset names to values
// (Coordinates has 3 per particle); MassTable[0] = mass_table0.
void write_gadget_hdf5(const std::string& path, std::size_t n,
                       const std::map<std::string, std::vector<double>>& datasets,
                       double mass_table0 = 0.0);

// The datasets of a valid little scene: n particles on a jittered line, every column present.
std::map<std::string, std::vector<double>> small_scene(std::size_t n);

}  // namespace sphstream::test
