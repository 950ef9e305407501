// The program's allocation policy: large blocks on transparent huge pages, and freed memory kept
// for the next frame.
//
// Huge pages.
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
//
// Memory kept. glibc serves blocks above its mmap threshold (128 KiB, rising to at most 32 MiB)
// with mmap and returns them with munmap, and trims the heap's top above 128 KiB: every frame's
// arrays were fresh pages again, faulted in and zeroed by the kernel. On the dam break (25·10³
// particles, 640x360 iso) the 3.7 MB ray-state image alone cost 13 ms a frame, a fifth of the
// frame. With mmap off and a 1 GiB trim threshold (mallopt, glibc only; the sanitizers keep their
// own allocator) a frame reuses the previous frame's pages: the dam break's median frame went
// from 0.077 to 0.051 s, a 10⁷-particle store's column frame at 512² from 1.13-1.19 to
// 0.92-0.96 s, at the same peak RSS. (glibc still maps memory when the heap cannot grow.)
#include <sys/mman.h>
#if defined(__GLIBC__)
#include <malloc.h>
#endif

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

#if !defined(SPHSTREAM_SANITIZED) && defined(__GLIBC__)
namespace {

// Before main: the first large arrays (a snapshot's columns) are allocated by then.
const bool kept_memory = [] {
  mallopt(M_MMAP_MAX, 0);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  return true;
}();

}  // namespace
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
