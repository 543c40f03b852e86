// Storage for the large arrays that the triangular solves stream through (the factor's
// blocks and row indices): from 2 MiB on, memory aligned to 2 MiB and advised for Linux's
// transparent huge pages (madvise MADV_HUGEPAGE; granted where
// /sys/kernel/mm/transparent_hugepage/enabled is "madvise" or "always", plain pages
// elsewhere, and on systems without MADV_HUGEPAGE). A sweep over a factor of a hundred MB or
// more then takes fewer TLB misses and runs faster (docs/performance.md, "Measurements behind
// the code").
#pragma once
#include <cstddef>
#include <cstdlib>
#include <new>
#include <sys/mman.h>
#include <vector>

namespace thicken {

template <class T>
struct HugePageAllocator {
  using value_type = T;
  static constexpr std::size_t kPage = std::size_t(2) << 20;
  HugePageAllocator() = default;
  template <class U>
  HugePageAllocator(const HugePageAllocator<U>&) {}
  T* allocate(std::size_t n) {
    const std::size_t bytes = n * sizeof(T);
    if (bytes < kPage) return static_cast<T*>(::operator new(bytes));
    const std::size_t rounded = (bytes + kPage - 1) / kPage * kPage;
    void* p = std::aligned_alloc(kPage, rounded);
    if (!p) throw std::bad_alloc();
#ifdef MADV_HUGEPAGE
    madvise(p, rounded, MADV_HUGEPAGE);  // advice: where it is refused, plain pages
#endif
    return static_cast<T*>(p);
  }
  void deallocate(T* p, std::size_t n) {
    if (n * sizeof(T) < kPage) ::operator delete(p);
    else std::free(p);
  }
};
template <class T, class U>
bool operator==(const HugePageAllocator<T>&, const HugePageAllocator<U>&) { return true; }
template <class T, class U>
bool operator!=(const HugePageAllocator<T>&, const HugePageAllocator<U>&) { return false; }

template <class T>
using HugePageVector = std::vector<T, HugePageAllocator<T>>;

}  // namespace thicken
