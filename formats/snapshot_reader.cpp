// open_snapshot(): picks the reader from the first bytes of the first file (never from its name)
// and read_snapshot(), the whole snapshot in memory.
#include "formats/snapshot_reader.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>

#include "formats/gadget_binary_reader.h"
#include "formats/hdf5_reader.h"
#include "formats/input_error.h"
#include "formats/raw_format.h"

namespace sphstream::formats {

namespace {

enum class Format { Hdf5, GadgetBinary, Raw };

constexpr unsigned char kHdf5Signature[8] = {0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n'};

Format sniff(const std::string& path) {
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> f(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!f) throw InputError(path, "", -1, std::string("cannot open: ") + std::strerror(errno));
  unsigned char head[8] = {};
  const std::size_t got = std::fread(head, 1, sizeof head, f.get());
  if (got == 8 && std::memcmp(head, kHdf5Signature, 8) == 0) return Format::Hdf5;
  if (is_raw_magic(head, got)) return Format::Raw;
  if (got >= 4) {
    // A GADGET file opens with the Fortran record marker of the 256-byte header (format 1) or of
    // the 8-byte "HEAD" label (format 2), in either byte order.
    const unsigned char le256[4] = {0, 1, 0, 0}, be256[4] = {0, 0, 1, 0};
    const unsigned char le8[4] = {8, 0, 0, 0}, be8[4] = {0, 0, 0, 8};
    for (const unsigned char* m : {le256, be256, le8, be8})
      if (std::memcmp(head, m, 4) == 0) return Format::GadgetBinary;
  }
  // HDF5 files with a user block carry the signature at byte 512, 1024, 2048, ...
  for (long offset = 512; offset <= (1L << 20); offset *= 2) {
    if (std::fseek(f.get(), offset, SEEK_SET) != 0 || std::fread(head, 1, 8, f.get()) != 8) break;
    if (std::memcmp(head, kHdf5Signature, 8) == 0) return Format::Hdf5;
  }
  throw InputError(path, "", -1,
                   "unknown format: not HDF5, GADGET binary (format 1 or 2) or sphstream raw");
}

}  // namespace

std::unique_ptr<SnapshotReader> open_snapshot(const std::vector<std::string>& paths,
                                              const ReadOptions& options) {
  if (paths.empty()) throw std::invalid_argument("open_snapshot: no input files");
  switch (sniff(paths.front())) {
    case Format::Hdf5:
      return open_hdf5_snapshot(paths, options);
    case Format::GadgetBinary:
      return open_gadget_binary_snapshot(paths, options);
    case Format::Raw:
      return open_raw_snapshot(paths, options);
  }
  throw std::logic_error("open_snapshot: unhandled format");
}

ParticleBatch read_snapshot(const std::vector<std::string>& paths, const ReadOptions& options,
                            SnapshotInfo* info) {
  const std::unique_ptr<SnapshotReader> reader = open_snapshot(paths, options);
  if (info) *info = reader->info();
  return read_all(*reader, paths.front());
}

ParticleBatch read_all(SnapshotReader& reader, const std::string& file) {
  try {
    return reader.read(0, reader.info().count);
  } catch (const std::bad_alloc&) {
    // A header may declare any count (2^30 particles in a 3.8 KB file): name the file.
    throw InputError(
        file, "", -1,
        "the header's " + std::to_string(reader.info().count) + " particles do not fit in memory");
  }
}

}  // namespace sphstream::formats
