#include "formats/hdf5_util.h"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <map>
#include <mutex>

#include "formats/input_error.h"

namespace sphstream::formats::hdf5 {

namespace {

// The handler may only call async-signal-safe functions: the message is formatted beforehand.
char crash_message[4096];
std::size_t crash_length = 0;
volatile std::sig_atomic_t crash_armed = 0;
struct sigaction previous_segv, previous_bus;

void on_library_crash(int signal) {
  if (crash_armed) {
    [[maybe_unused]] const ssize_t n = ::write(2, crash_message, crash_length);
    ::_exit(1);
  }
  // Not inside a guard: the fault is ours; the previous action (a core dump) takes it when the
  // faulting instruction runs again.
  ::sigaction(signal, signal == SIGSEGV ? &previous_segv : &previous_bus, nullptr);
}

void arm(const std::string& file) {
  const std::string m = "sphstream: error: " + file +
                        ": libhdf5 crashed reading it (corrupt HDF5 metadata; README, Limits)\n";
  crash_length = std::min(m.size(), sizeof crash_message);
  std::memcpy(crash_message, m.data(), crash_length);
  crash_armed = 1;
}

}  // namespace

CrashGuard::CrashGuard(const std::string& file) {
#ifndef SPHSTREAM_SANITIZED
  static std::once_flag installed;
  std::call_once(installed, [] {
    struct sigaction action {};
    action.sa_handler = on_library_crash;
    sigemptyset(&action.sa_mask);
    ::sigaction(SIGSEGV, &action, &previous_segv);
    ::sigaction(SIGBUS, &action, &previous_bus);
  });
  armed_before_ = crash_armed;
  previous_.assign(crash_message, crash_length);
  arm(file);
#else
  (void)file;
#endif
}

CrashGuard::~CrashGuard() {
#ifndef SPHSTREAM_SANITIZED
  crash_armed = 0;
  crash_length = previous_.size();
  std::memcpy(crash_message, previous_.data(), crash_length);
  crash_armed = armed_before_;
#endif
}

bool standard_numeric(hid_t type) {
  const hid_t standard[] = {H5T_IEEE_F32LE, H5T_IEEE_F32BE, H5T_IEEE_F64LE, H5T_IEEE_F64BE,
                            H5T_STD_I8LE,   H5T_STD_I8BE,   H5T_STD_U8LE,   H5T_STD_U8BE,
                            H5T_STD_I16LE,  H5T_STD_I16BE,  H5T_STD_U16LE,  H5T_STD_U16BE,
                            H5T_STD_I32LE,  H5T_STD_I32BE,  H5T_STD_U32LE,  H5T_STD_U32BE,
                            H5T_STD_I64LE,  H5T_STD_I64BE,  H5T_STD_U64LE,  H5T_STD_U64BE};
  for (const hid_t t : standard)
    if (H5Tequal(type, t) > 0) return true;
  return false;
}

// Whether the relative link path "A/B/C" resolves (H5Lexists needs each prefix to exist).
bool exists(hid_t loc, const std::string& path) {
  QuietErrors quiet;
  for (std::size_t pos = 0;; ++pos) {
    pos = path.find('/', pos);
    if (H5Lexists(loc, path.substr(0, pos).c_str(), H5P_DEFAULT) <= 0) return false;
    if (pos == std::string::npos) return true;
  }
}

namespace {

struct Image {
  const void* bytes;
  std::size_t size;
};

// Registered MemoryImages by name (a handful at most; guarded, readers may run on threads).
std::mutex images_mutex;
std::map<std::string, Image>& images() {
  static std::map<std::string, Image> m;
  return m;
}

std::optional<Image> image_named(const std::string& name) {
  std::lock_guard lock(images_mutex);
  const auto it = images().find(name);
  return it == images().end() ? std::nullopt : std::optional<Image>(it->second);
}

// The file access list opening `image` read-only in memory: the core driver without a backing
// store, started from a copy HDF5 makes of the bytes.
Hid memory_access(const Image& image, const std::string& name) {
  Hid fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose, "create a file access list");
  // HDF5 takes no empty image: an empty file is no HDF5 file.
  if (image.size == 0) throw InputError(name, "", -1, "empty file, not HDF5");
  if (H5Pset_fapl_core(fapl.get(), 1 << 16, false) < 0 ||
      H5Pset_file_image(fapl.get(), const_cast<void*>(image.bytes), image.size) < 0)
    throw InputError(name, "", -1, "HDF5 cannot hold it in memory (core driver)");
  return fapl;
}

}  // namespace

MemoryImage::MemoryImage(std::string name, const void* bytes, std::size_t size)
    : name_(std::move(name)) {
  std::lock_guard lock(images_mutex);
  images()[name_] = {bytes, size};
}

MemoryImage::~MemoryImage() {
  std::lock_guard lock(images_mutex);
  images().erase(name_);
}

Hid open_file(const std::string& path) {
  QuietErrors quiet;
  const std::optional<Image> image = image_named(path);
  const Hid fapl = image ? memory_access(*image, path) : Hid();
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, image ? fapl.get() : H5P_DEFAULT);
  if (f < 0)
    throw InputError(path, "", -1,
                     image || std::filesystem::exists(path)
                         ? "cannot open as HDF5 (truncated or corrupt?)"
                         : "no such file");
  return Hid(f, H5Fclose);
}

// A numeric attribute of object `obj` converted to double; nullopt when absent.
std::optional<std::vector<double>> attribute(hid_t file, const std::string& obj, const char* name) {
  if (!exists(file, obj)) return std::nullopt;
  QuietErrors quiet;
  if (H5Aexists_by_name(file, obj.c_str(), name, H5P_DEFAULT) <= 0) return std::nullopt;
  Hid a(H5Aopen_by_name(file, obj.c_str(), name, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!a.valid()) return std::nullopt;
  Hid type(H5Aget_type(a.get()), H5Tclose);
  if (!type.valid() || !standard_numeric(type.get())) return std::nullopt;
  Hid space(H5Aget_space(a.get()), H5Sclose);
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  // A header attribute is a handful of numbers; a corrupt extent must not size an allocation.
  if (n <= 0 || n > 4096) return std::nullopt;
  std::vector<double> v(static_cast<std::size_t>(n));
  if (H5Aread(a.get(), H5T_NATIVE_DOUBLE, v.data()) < 0) return std::nullopt;
  return v;
}

// The shape of dataset `path` if it is a numeric per-particle dataset with `rows` rows.
std::optional<Shape> per_particle_shape(hid_t file, const std::string& path, std::uint64_t rows) {
  QuietErrors quiet;
  H5O_info_t oinfo;
  if (H5Oget_info_by_name(file, path.c_str(), &oinfo, H5P_DEFAULT) < 0 ||
      oinfo.type != H5O_TYPE_DATASET)
    return std::nullopt;
  Hid d(H5Dopen2(file, path.c_str(), H5P_DEFAULT), H5Dclose);
  if (!d.valid()) return std::nullopt;
  Hid type(H5Dget_type(d.get()), H5Tclose);
  if (!type.valid() || !standard_numeric(type.get())) return std::nullopt;
  Hid space(H5Dget_space(d.get()), H5Sclose);
  if (!space.valid() || H5Sget_simple_extent_type(space.get()) != H5S_SIMPLE) return std::nullopt;
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 1 || rank > 2) return std::nullopt;
  hsize_t dims[2] = {0, 1};
  if (H5Sget_simple_extent_dims(space.get(), dims, nullptr) != rank) return std::nullopt;
  if (dims[0] != rows || (rank == 2 && dims[1] != 1 && dims[1] != 3)) return std::nullopt;
  return Shape{rank, static_cast<int>(rank == 2 ? dims[1] : 1)};
}

// Names of the links in group `group`.
std::vector<std::string> group_members(hid_t file, const std::string& group) {
  std::vector<std::string> names;
  if (!exists(file, group)) return names;
  QuietErrors quiet;  // a corrupt B-tree printed HDF5's whole diagnostic stack from here
  Hid g(H5Gopen2(file, group.c_str(), H5P_DEFAULT), H5Gclose);
  if (!g.valid()) return names;
  auto collect = [](hid_t, const char* name, const H5L_info_t*, void* out) -> herr_t {
    static_cast<std::vector<std::string>*>(out)->push_back(name);
    return 0;
  };
  hsize_t idx = 0;
  H5Literate(g.get(), H5_INDEX_NAME, H5_ITER_INC, &idx, collect, &names);
  return names;
}

}  // namespace sphstream::formats::hdf5
