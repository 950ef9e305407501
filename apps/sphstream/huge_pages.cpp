// Large allocations of the program on transparent huge pages.
//
// A frame's arrays are large and short-lived: the particles read (8 bytes × fields × N), their
// view-space copy, the splats, the images. Each is fresh memory, and on this project's machines
// (virtual machines, 4 KiB pages) faulting it in cost as much as the rendering itself: a
// 10⁶-particle column render spent 0.35 of its 0.67 s in page faults and the kernel's zeroing.
// Asking for huge pages (madvise MADV_HUGEPAGE, honoured where the system's THP mode is
// "madvise" or "always") takes one fault per 2 MiB instead of per 4 KiB. This replaces the
// program's global operator new (not the libraries'): memory still comes from malloc and goes
// back to free, and only blocks of formats::kHugePageAdviceBytes or more are advised, before
// their first touch. The libraries advise their own large arrays (formats/huge_pages.h), so that
// programs without this operator new (the Python module) get huge pages for those too.
// Sanitizer builds keep their own operator new.
#include <sys/mman.h>

#include <cstdlib>
#include <new>

#include "formats/huge_pages.h"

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

void* allocate(std::size_t n) {
  void* p = std::malloc(n ? n : 1);
  if (!p) throw std::bad_alloc();
  sphstream::formats::advise_huge_pages(p, n);  // blocks of kHugePageAdviceBytes or more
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
