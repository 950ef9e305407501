#include "formats/output_guard.h"

#include <sys/stat.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "formats/raw_format.h"
#include "formats/store_layout.h"

namespace sphstream::formats {
namespace {

// Whether the first bytes of an existing file say it is of `kind`. Snapshots are any format a
// reader opens (HDF5 with its signature at 0 or after a user block, GADGET binary, raw); the
// video container is left to ffmpeg (ftyp/Matroska/RIFF are all common).
bool is_kind(const std::string& path, OutputKind kind) {
  std::ifstream in(path, std::ios::binary);
  unsigned char head[16] = {};
  in.read(reinterpret_cast<char*>(head), sizeof head);
  const auto got = static_cast<std::size_t>(in.gcount());
  auto starts = [&](const void* magic, std::size_t n) {
    return got >= n && std::memcmp(head, magic, n) == 0;
  };
  switch (kind) {
    case OutputKind::Png:
      return starts("\x89PNG\r\n\x1a\n", 8);
    case OutputKind::Npy:
      return starts("\x93NUMPY", 6);
    case OutputKind::Json: {
      const auto* first = std::find_if(head, head + got, [](unsigned char c) {
        return c != ' ' && c != '\n' && c != '\r' && c != '\t';
      });
      return first != head + got && (*first == '{' || *first == '[');
    }
    case OutputKind::Store:
      return starts(formats::kStoreMagic, sizeof formats::kStoreMagic);
    case OutputKind::Snapshot: {
      const unsigned char le256[4] = {0, 1, 0, 0}, be256[4] = {0, 0, 1, 0};
      const unsigned char le8[4] = {8, 0, 0, 0}, be8[4] = {0, 0, 0, 8};
      return starts("\x89HDF\r\n\x1a\n", 8) || formats::is_raw_magic(head, got) ||
             starts(le256, 4) || starts(be256, 4) || starts(le8, 4) || starts(be8, 4);
    }
    case OutputKind::Video:
      return true;
  }
  return false;
}

const char* kind_name(OutputKind kind) {
  switch (kind) {
    case OutputKind::Png:
      return "a PNG image";
    case OutputKind::Npy:
      return "a .npy array";
    case OutputKind::Json:
      return "a JSON file";
    case OutputKind::Store:
      return "a sphstream store";
    case OutputKind::Snapshot:
      return "a snapshot";
    case OutputKind::Video:
      return "a video";
  }
  return "";
}

std::string normalised(const std::string& path) {
  return std::filesystem::weakly_canonical(std::filesystem::absolute(path)).string();
}

}  // namespace

OutputGuard::OutputGuard(const std::vector<std::string>& inputs, bool force) : force_(force) {
  for (const std::string& in : inputs) {
    struct stat st {};
    if (::stat(in.c_str(), &st) == 0) inputs_.push_back({{st.st_dev, st.st_ino}, in});
  }
}

void OutputGuard::claim(const std::string& option, const std::string& path, OutputKind kind) {
  const std::string where = option + " " + path + ": ";
  const std::string norm = normalised(path);
  if (std::find(outputs_.begin(), outputs_.end(), norm) != outputs_.end())
    throw std::invalid_argument(where + "named for two outputs");
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0) {
    for (const auto& [id, input] : inputs_)
      if (id == Identity{st.st_dev, st.st_ino})
        throw std::invalid_argument(where + "is the input " + input +
                                    "; refusing to write over it");
    if (!S_ISREG(st.st_mode))
      throw std::invalid_argument(where + "exists and is not a regular file");
    if (!force_ && st.st_size > 0 && !is_kind(path, kind))
      throw std::invalid_argument(where + "exists and is not " + kind_name(kind) +
                                  "; refusing to replace it (--force does)");
  }
  outputs_.push_back(norm);
}

}  // namespace sphstream::formats
