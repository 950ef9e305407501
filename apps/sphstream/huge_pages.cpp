// Large allocations of the program on transparent huge pages.
//
// A frame's arrays are large and short-lived: the particles read (8 bytes × fields × N), their
// view-space copy, the splats, the images. Each is fresh memory, and on this project's machines
// (virtual machines, 4 KiB pages) faulting it in cost as much as the rendering itself: a
// 10⁶-particle column render spent 0.35 of its 0.67 s in page faults and the kernel's zeroing.
// Asking for huge pages (madvise MADV_HUGEPAGE, honoured where the system's THP mode is
// "madvise" or "always") takes one fault per 2 MiB instead of per 4 KiB. This replaces the
// program's global operator new (not the libraries'): memory still comes from malloc and goes
// back to free, and only blocks of kHugeBytes or more are advised, before their first touch.
// Sanitizer builds keep their own operator new.
#include <sys/mman.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <new>

#if defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(memory_sanitizer)
#define SPHSTREAM_SANITIZED 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__)
#define SPHSTREAM_SANITIZED 1
#endif

#if !defined(SPHSTREAM_SANITIZED) && defined(__linux__) && defined(MADV_HUGEPAGE)
namespace {

constexpr std::size_t kHugeBytes = std::size_t(4) << 20;

void* allocate(std::size_t n) {
  void* p = std::malloc(n ? n : 1);
  if (!p) throw std::bad_alloc();
  if (n >= kHugeBytes) {
    // The whole pages inside the block (malloc's header shares the first one with its
    // neighbour); advice is only a hint, so its failure is no error.
    static const std::uintptr_t page = std::uintptr_t(::sysconf(_SC_PAGESIZE));
    const std::uintptr_t a = (std::uintptr_t(p) + page - 1) & ~(page - 1);
    const std::uintptr_t b = (std::uintptr_t(p) + n) & ~(page - 1);
    if (b > a) ::madvise(reinterpret_cast<void*>(a), b - a, MADV_HUGEPAGE);
  }
  return p;
}

}  // namespace

void* operator new(std::size_t n) { return allocate(n); }
void* operator new[](std::size_t n) { return allocate(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  try {
    return allocate(n);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t n, const std::nothrow_t& t) noexcept { return operator new(n, t); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
#endif
