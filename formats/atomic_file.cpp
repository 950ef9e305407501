#include "formats/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>

namespace sphstream::formats {

AtomicFile::AtomicFile(std::string path)
    : path_(std::move(path)), temp_(path_ + ".tmp-" + std::to_string(::getpid())) {}

AtomicFile::AtomicFile(std::string path, FileWrite how) : AtomicFile(std::move(path)) {
  if (how == FileWrite::InPlace) temp_ = path_, committed_ = true;
}

AtomicFile::~AtomicFile() {
  if (!committed_) std::remove(temp_.c_str());
}

void AtomicFile::commit() {
  if (committed_) return;  // in place (or committed already)
  const int fd = ::open(temp_.c_str(), O_RDONLY);
  if (fd < 0) throw std::runtime_error(temp_ + ": cannot open for fsync: " + std::strerror(errno));
  const int rc = ::fsync(fd);
  ::close(fd);
  if (rc != 0) throw std::runtime_error(temp_ + ": fsync failed: " + std::strerror(errno));
  if (std::rename(temp_.c_str(), path_.c_str()) != 0)
    throw std::runtime_error(path_ + ": cannot rename into place: " + std::strerror(errno));
  committed_ = true;
}

}  // namespace sphstream::formats
