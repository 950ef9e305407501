// Small RAII and query helpers over the HDF5 C API, shared by the GADGET HDF5 reader and writer.
#pragma once

#include <hdf5.h>

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace sphstream::formats::hdf5 {

// Owns an HDF5 identifier and closes it with the matching H5*close.
class Hid {
 public:
  using Closer = herr_t (*)(hid_t);
  Hid() = default;
  Hid(hid_t id, Closer close) : id_(id), close_(close) {}
  // Throws std::runtime_error "HDF5: cannot WHAT" when `id` is invalid (a failed create/open).
  Hid(hid_t id, Closer close, const std::string& what) : id_(id), close_(close) {
    if (id < 0) throw std::runtime_error("HDF5: cannot " + what);
  }
  Hid(Hid&& o) noexcept : id_(o.id_), close_(o.close_) { o.id_ = -1; }
  Hid& operator=(Hid&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = o.id_;
      close_ = o.close_;
      o.id_ = -1;
    }
    return *this;
  }
  Hid(const Hid&) = delete;
  Hid& operator=(const Hid&) = delete;
  ~Hid() { reset(); }
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  void reset() {
    if (id_ >= 0 && close_) close_(id_);
    id_ = -1;
  }
  // Closes now and reports failure (a failed H5Fclose means the file was not fully flushed).
  void close_checked(const std::string& what) {
    const hid_t id = id_;
    id_ = -1;
    if (id >= 0 && close_ && close_(id) < 0) throw std::runtime_error("HDF5: cannot close " + what);
  }

 private:
  hid_t id_ = -1;
  Closer close_ = nullptr;
};

// libhdf5 1.10 dereferences NULL when an allocation it sized from corrupt metadata fails (a
// 278 GB local heap in H5C_protect, then a memcpy from NULL in H5F__accum_read: found by the
// fuzz campaign), so the program died of SIGSEGV before sphstream saw an error. While a guard
// lives, a SIGSEGV or SIGBUS prints one line naming `file` and exits with status 1; outputs are
// only ever renamed into place when whole, so nothing half-written is left at their paths.
// Guards nest (the innermost file is named). Not in sanitizer builds: their reports say more.
class CrashGuard {
 public:
  explicit CrashGuard(const std::string& file);
  ~CrashGuard();
  CrashGuard(const CrashGuard&) = delete;
  CrashGuard& operator=(const CrashGuard&) = delete;

 private:
  std::string previous_;
  bool armed_before_ = false;
};

// Silences HDF5's error-stack printing while a failure is expected and reported by us.
class QuietErrors {
 public:
  QuietErrors() {
    H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~QuietErrors() { H5Eset_auto2(H5E_DEFAULT, func_, data_); }
  QuietErrors(const QuietErrors&) = delete;
  QuietErrors& operator=(const QuietErrors&) = delete;

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

// Whether `type` is one HDF5 converts to double safely: a standard integer (8-64 bits, either
// byte order and sign) or an IEEE float32/float64. A corrupt file may declare a float with a
// nonsense precision, offset or exponent layout, which libhdf5's converter reads out of bounds
// (SIGBUS in H5T__bit_copy); such types are refused before any read.
bool standard_numeric(hid_t type);

// Whether the relative link path "A/B/C" resolves (H5Lexists needs each prefix to exist).
bool exists(hid_t loc, const std::string& path);
// Opens read-only; throws InputError naming the file ("no such file" or "cannot open as HDF5").
// A name registered as a MemoryImage opens that image instead, through the core driver.
Hid open_file(const std::string& path);

// An HDF5 file held in memory under a name: while it lives, open_file(name) (and so the HDF5
// snapshot reader given that name) reads `bytes` through HDF5's core driver, never the file
// system. The fuzz target reads mutated files this way; `bytes` must outlive the image.
class MemoryImage {
 public:
  MemoryImage(std::string name, const void* bytes, std::size_t size);
  ~MemoryImage();
  MemoryImage(const MemoryImage&) = delete;
  MemoryImage& operator=(const MemoryImage&) = delete;

 private:
  std::string name_;
};
// A numeric attribute of object `obj` converted to double; nullopt when absent.
std::optional<std::vector<double>> attribute(hid_t file, const std::string& obj, const char* name);
// Names of the links in group `group` (none when it does not exist).
std::vector<std::string> group_members(hid_t file, const std::string& group);

// Shape of a per-particle dataset: rows must equal the particle count; 1 or 3 components.
struct Shape {
  int rank = 0;
  int components = 0;
};
// The shape of dataset `path` if it is a numeric per-particle dataset with `rows` rows.
std::optional<Shape> per_particle_shape(hid_t file, const std::string& path, std::uint64_t rows);

}  // namespace sphstream::formats::hdf5
