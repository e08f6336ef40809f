// Cache-line aligned storage for the structure-of-arrays grain state.
//
// 64-byte alignment is one AVX-512 register and one cache line: the SIMD kernel of the
// speed issue loads whole lines without split accesses.
#pragma once

#include <cstddef>
#include <cstdlib>
#include <new>
#include <vector>

namespace vd {

inline constexpr std::size_t kAlignBytes = 64;

template <class T>
struct AlignedAllocator {
  using value_type = T;
  AlignedAllocator() = default;
  template <class U>
  AlignedAllocator(const AlignedAllocator<U>&) {}
  T* allocate(std::size_t n) {
    const std::size_t bytes = (n * sizeof(T) + kAlignBytes - 1) / kAlignBytes * kAlignBytes;
    void* p = std::aligned_alloc(kAlignBytes, bytes == 0 ? kAlignBytes : bytes);
    if (p == nullptr) throw std::bad_alloc();
    return static_cast<T*>(p);
  }
  void deallocate(T* p, std::size_t) { std::free(p); }
  template <class U>
  bool operator==(const AlignedAllocator<U>&) const { return true; }
  template <class U>
  bool operator!=(const AlignedAllocator<U>&) const { return false; }
};

template <class T>
using AlignedVector = std::vector<T, AlignedAllocator<T>>;

}  // namespace vd
