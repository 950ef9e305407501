// The record structure of GADGET binary snapshots (formats 1 and 2), as the reader sees it:
// positioned reads of a part, its header, and each data block classified (rows per particle type,
// components, element size from the record length) by scan(), which reads nothing but the
// header and the record markers.
#pragma once

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <bit>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "formats/input_error.h"

namespace sphstream::formats::gadget_binary {

constexpr int kTypes = 6;
constexpr std::uint32_t kHeaderBytes = 256;

// A file opened for positioned reads; `swap` says whether its byte order differs from ours.
class InputFile {
 public:
  explicit InputFile(std::string path) : path_(std::move(path)) {
    fd_ = ::open(path_.c_str(), O_RDONLY | O_CLOEXEC);
    struct stat st {};
    if (fd_ < 0 || ::fstat(fd_, &st) != 0)
      throw InputError(path_, "", -1, std::string("cannot open: ") + std::strerror(errno));
    size_ = static_cast<std::uint64_t>(st.st_size);
  }
  ~InputFile() {
    if (fd_ >= 0) ::close(fd_);
  }
  InputFile(const InputFile&) = delete;
  InputFile& operator=(const InputFile&) = delete;

  const std::string& path() const { return path_; }
  std::uint64_t size() const { return size_; }

  // Exactly n bytes at `offset`; InputError naming `block` if the file ends before.
  void read(std::uint64_t offset, void* out, std::size_t n, const std::string& block) const {
    auto* p = static_cast<unsigned char*>(out);
    while (n > 0) {
      const ssize_t got = ::pread(fd_, p, n, static_cast<off_t>(offset));
      if (got < 0 && errno == EINTR) continue;
      if (got <= 0)
        throw InputError(
            path_, block, -1,
            fmt::format("truncated or unreadable: expected {} more bytes at byte {}", n, offset));
      p += got;
      n -= static_cast<std::size_t>(got);
      offset += static_cast<std::uint64_t>(got);
    }
  }

 private:
  std::string path_;
  int fd_ = -1;
  std::uint64_t size_ = 0;
};

template <typename U>
U load(const unsigned char* p, bool swap) {
  U v;
  std::memcpy(&v, p, sizeof v);
  if (swap) {
    if constexpr (sizeof(U) == 4) v = __builtin_bswap32(v);
    if constexpr (sizeof(U) == 8) v = __builtin_bswap64(v);
  }
  return v;
}
inline double load_f64(const unsigned char* p, bool swap) {
  return std::bit_cast<double>(load<std::uint64_t>(p, swap));
}

// The 256-byte GADGET header (io.c io_header): npart[6] i4, massarr[6] f8, time f8, redshift f8,
// flag_sfr i4, flag_feedback i4, npartTotal[6] u4 at 96, flag_cooling i4, num_files i4 at 124,
// BoxSize f8 at 128, Omega0, OmegaLambda, HubbleParam f8, flag_stellarage, flag_metals i4,
// npartTotalHighWord[6] u4 at 168, flag_entropy_instead_u i4 at 192, then padding.
struct Header {
  std::array<std::uint64_t, kTypes> npart{};
  std::array<double, kTypes> massarr{};
  std::array<std::uint64_t, kTypes> total{};  // npartTotal + (npartTotalHighWord << 32)
  double time = 0, redshift = 0, box_size = 0;
  std::int64_t num_files = 1;
};

// One data block: where its bytes are and how its rows map to particle types.
struct Block {
  std::string name;  // label without padding: "POS", "HSML"
  std::uint64_t offset = 0, bytes = 0;
  bool usable = false;  // classified: components, element size and rows known
  int components = 1, elem_size = 8;
  bool integer = false;
  std::array<std::int64_t, kTypes> first_row{};  // row of each type's first particle; -1: absent
};

struct Part {
  std::string path;
  bool swap = false;
  int format = 1;
  Header header;
  std::vector<Block> blocks;
  std::string last_block;  // for "the file ends after block X"

  const Block* find(const std::string& name) const {
    for (const Block& b : blocks)
      if (b.name == name) return &b;
    return nullptr;
  }
};

// Opens `path` and classifies its blocks; InputError naming the file and block for bad markers,
// a truncated file or an unknown layout.
Part scan(const std::string& path);

}  // namespace sphstream::formats::gadget_binary
