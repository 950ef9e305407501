// FileMapping (file_mapping.h): mmap of a page-aligned range around the bytes asked for.
#include "formats/file_mapping.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <mutex>

#include "formats/input_error.h"

namespace sphstream::formats {

namespace {

// A mapped page of a file that another program truncates after it was mapped raises SIGBUS when
// read: the process would die with "Bus error" and no word of the file. The mappings are listed
// here, where a signal handler may read them (fixed slots, atomics, no allocation), and a bus
// error inside one ends the program with a line naming the file and exit status 1. A bus error
// elsewhere goes to the handler that was there before (or the default action).
struct MappedRange {
  std::atomic<const unsigned char*> begin{nullptr};
  std::atomic<std::size_t> length{0};
  char path[1024] = {};
};
constexpr int kRanges = 256;  // a snapshot of 64 part files maps 192: beyond that, unnamed
MappedRange g_ranges[kRanges];
struct sigaction g_previous {};

void write_all(const char* text, std::size_t n) {
  while (n > 0) {
    const ssize_t w = ::write(STDERR_FILENO, text, n);
    if (w <= 0) return;
    text += w, n -= std::size_t(w);
  }
}

void on_bus_error(int signal, siginfo_t* info, void* context) {
  const auto* at = static_cast<const unsigned char*>(info->si_addr);
  for (const MappedRange& r : g_ranges) {
    const unsigned char* begin = r.begin.load(std::memory_order_acquire);
    if (begin && at >= begin && at < begin + r.length.load(std::memory_order_relaxed)) {
      constexpr char kWhat[] =
          ": the file changed while it was being read (truncated by another program?)\n";
      write_all("sphstream: ", 11);
      write_all(r.path, std::strlen(r.path));
      write_all(kWhat, sizeof kWhat - 1);
      ::_exit(1);
    }
  }
  // Not ours: the previous handler, or the default action (raised again, it is delivered as
  // this handler returns).
  if (g_previous.sa_flags & SA_SIGINFO) {
    if (g_previous.sa_sigaction) return g_previous.sa_sigaction(signal, info, context);
  } else if (g_previous.sa_handler != SIG_DFL && g_previous.sa_handler != SIG_IGN) {
    return g_previous.sa_handler(signal);
  }
  ::signal(SIGBUS, SIG_DFL);
  ::raise(signal);
}

void install_bus_error_handler() {
  static std::once_flag once;
  std::call_once(once, [] {
    struct sigaction action {};
    action.sa_sigaction = on_bus_error;
    action.sa_flags = SA_SIGINFO;
    sigemptyset(&action.sa_mask);
    ::sigaction(SIGBUS, &action, &g_previous);
  });
}

// The slot the range took, or −1 when all are taken.
int add_range(const unsigned char* begin, std::size_t length, const std::string& path) {
  for (int i = 0; i < kRanges; ++i) {
    const unsigned char* expected = nullptr;
    // Claimed with a placeholder first, so that the handler never sees a half-written path.
    static const unsigned char kClaimed = 0;
    if (!g_ranges[i].begin.compare_exchange_strong(expected, &kClaimed)) continue;
    g_ranges[i].length.store(0, std::memory_order_relaxed);
    std::strncpy(g_ranges[i].path, path.c_str(), sizeof g_ranges[i].path - 1);
    g_ranges[i].length.store(length, std::memory_order_relaxed);
    g_ranges[i].begin.store(begin, std::memory_order_release);
    return i;
  }
  return -1;
}

}  // namespace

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
    install_bus_error_handler();
    slot_ = add_range(static_cast<const unsigned char*>(base_), length_, path);
  }
  ::close(fd);  // the mapping keeps the file
}

FileMapping::~FileMapping() {
  if (slot_ >= 0) g_ranges[slot_].begin.store(nullptr, std::memory_order_release);
  if (base_) ::munmap(base_, length_);
}

}  // namespace sphstream::formats
