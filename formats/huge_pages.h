// Large arrays on transparent huge pages. A first write to a fresh 4 KiB page is a page fault;
// on the VMs measured (bench/results/column_cpu.md) it costs ~10 µs, so faulting in 512 MiB took
// 1.4 s where writing it again took 0.02 s, and a 2 MiB page took 30× less per byte. Asking the
// kernel for huge pages (madvise MADV_HUGEPAGE: honoured where THP is "always" or "madvise", a
// no-op where it is "never") before an array is first written turns ~500 faults into one.
#pragma once

#include <cstddef>

namespace sphstream::formats {

// Arrays at least this large are advised; smaller ones gain little and may share pages.
inline constexpr std::size_t kHugePageAdviceBytes = std::size_t(4) << 20;

// Advises the whole pages inside [data, data + bytes) when bytes >= kHugePageAdviceBytes.
// Best effort: failures are ignored (the memory stays on small pages).
void advise_huge_pages(void* data, std::size_t bytes) noexcept;

// v.resize(n), with the storage allocated and advised before the new elements are written.
template <class Vector>
void resize_on_huge_pages(Vector& v, std::size_t n) {
  if (n > v.capacity()) {
    v.reserve(n);
    advise_huge_pages(v.data(), v.capacity() * sizeof(*v.data()));
  }
  v.resize(n);
}

}  // namespace sphstream::formats
