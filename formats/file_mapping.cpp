// FileMapping (file_mapping.h): mmap of a page-aligned range around the bytes asked for.
#include "formats/file_mapping.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "formats/input_error.h"

namespace sphstream::formats {

FileMapping::FileMapping(const std::string& path, std::uint64_t offset, std::uint64_t size) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw InputError(path, "", -1, std::string("cannot open: ") + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd, &st) != 0 || std::uint64_t(st.st_size) < offset + size) {
    ::close(fd);
    throw InputError(path, "", -1, "shorter than its datasets say (truncated?)");
  }
  const std::uint64_t page = std::uint64_t(::sysconf(_SC_PAGESIZE));
  const std::uint64_t start = offset / page * page;
  length_ = std::size_t(offset + size - start);
  if (length_ > 0) {
    // The pages are mapped in as the mapping is made (MAP_POPULATE): one call instead of a
    // fault per page when the renderer first reads them.
    base_ = ::mmap(nullptr, length_, PROT_READ, MAP_SHARED | MAP_POPULATE, fd, off_t(start));
    if (base_ == MAP_FAILED) {
      base_ = nullptr;
      const int err = errno;
      ::close(fd);
      throw InputError(path, "", -1, std::string("cannot map: ") + std::strerror(err));
    }
    data_ = static_cast<const unsigned char*>(base_) + (offset - start);
  }
  ::close(fd);  // the mapping keeps the file
}

FileMapping::~FileMapping() {
  if (base_) ::munmap(base_, length_);
}

}  // namespace sphstream::formats
