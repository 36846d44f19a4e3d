// aligned_vector.h — std::vector storage aligned to a cache line (64 bytes).
// What: AlignedVector<T> is std::vector<T> with an allocator whose blocks start on a 64-byte
// boundary (C++17 aligned operator new). How: the standard allocator interface, nothing else.
// Why: the padded 4-double vectors of the implicit step's product (sim/step_matrix.cpp) are
// read and written one 32-byte particle at a time; with malloc's 16-byte alignment every other
// particle straddles two cache lines. Limits: alignment only; the values are unchanged.
#pragma once

#include <cstddef>
#include <new>
#include <vector>

namespace partsim {

template <typename T>
struct CacheLineAllocator {
  using value_type = T;
  static constexpr std::align_val_t kAlign{64};
  CacheLineAllocator() = default;
  template <typename U>
  CacheLineAllocator(const CacheLineAllocator<U>&) noexcept {}
  T* allocate(std::size_t n) { return static_cast<T*>(::operator new(n * sizeof(T), kAlign)); }
  void deallocate(T* p, std::size_t) noexcept { ::operator delete(p, kAlign); }
  template <typename U>
  bool operator==(const CacheLineAllocator<U>&) const noexcept {
    return true;
  }
};

template <typename T>
using AlignedVector = std::vector<T, CacheLineAllocator<T>>;

}  // namespace partsim
