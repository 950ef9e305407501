// A std::vector whose resize() leaves new elements of trivial types unwritten. Large per-frame
// arrays (a splat per particle, the view particles) are then faulted in by the parallel passes
// that fill them instead of a serial memset first, and large ones are allocated on transparent
// huge pages (formats/huge_pages.h): on the machines measured, a fresh page costs more to fault in
// than the arithmetic that writes it (bench/results/column_cpu.md).
#pragma once

#include <memory>
#include <new>
#include <type_traits>
#include <utility>
#include <vector>

#include "formats/huge_pages.h"

namespace sphstream::runtime {

template <class T>
struct DefaultInitAllocator : std::allocator<T> {
  template <class U>
  struct rebind {
    using other = DefaultInitAllocator<U>;
  };
  DefaultInitAllocator() = default;
  template <class U>
  DefaultInitAllocator(const DefaultInitAllocator<U>&) noexcept {}
  T* allocate(std::size_t n) {
    T* p = std::allocator<T>::allocate(n);
    formats::advise_huge_pages(p, n * sizeof(T));
    return p;
  }
  // Value-initialisation (resize(n), vector(n)) becomes default-initialisation.
  template <class U>
  void construct(U* p) noexcept(std::is_nothrow_default_constructible_v<U>) {
    ::new (static_cast<void*>(p)) U;
  }
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    std::allocator_traits<std::allocator<T>>::construct(static_cast<std::allocator<T>&>(*this), p,
                                                        std::forward<Args>(args)...);
  }
};

template <class T>
using UninitializedVector = std::vector<T, DefaultInitAllocator<T>>;

}  // namespace sphstream::runtime
