// Candidates ordered by their gap at a list build, so that a step tests only those whose gap
// can have closed since: a gap shrinks by at most what the two bodies moved. Bucket 0 holds
// the candidates touching at the build, bucket b >= 1 those with gaps in [(b - 1) w, b w);
// when the gaps can have closed by at most c, the step tests buckets 0 .. 1 + floor(c / w),
// a prefix of the ordered list, and the candidates after it never touched since the build.
// The pairs of the engine and the walls' candidates use it.
#pragma once

#include <algorithm>
#include <cstdint>
#include <utility>
#include <vector>

namespace vd {

class GapBuckets {
 public:
  // 16 make a bucket 1/15 of the largest gap, finer than the grains move in a few steps
  static constexpr int kBuckets = 16;

  // for candidates whose gaps lie below max_gap_m
  void set_range(double max_gap_m) { width_m_ = max_gap_m / (kBuckets - 1); }
  int bucket(bool touching, double gap_m) const {
    return touching ? 0 : std::min(kBuckets - 1, 1 + static_cast<int>(gap_m / width_m_));
  }
  // the stable permutation (position -> candidate) that orders candidates by bucket[k]
  std::vector<std::uint32_t> order(const std::vector<std::uint8_t>& bucket) {
    std::uint32_t start[kBuckets + 1] = {};
    for (std::uint8_t b : bucket) ++start[b + 1];
    for (int b = 0; b < kBuckets; ++b) {
      start[b + 1] += start[b];
      end_[b] = start[b + 1];
    }
    std::vector<std::uint32_t> perm(bucket.size());
    for (std::size_t k = 0; k < bucket.size(); ++k) perm[start[bucket[k]]++] = static_cast<std::uint32_t>(k);
    return perm;
  }
  // `items` in that order (the boundaries' candidates, whole)
  template <class T>
  void sort(std::vector<T>& items, const std::vector<std::uint8_t>& bucket) {
    const std::vector<std::uint32_t> perm = order(bucket);
    std::vector<T> sorted(items.size());
    for (std::size_t q = 0; q < items.size(); ++q) sorted[q] = items[perm[q]];
    items = std::move(sorted);
  }
  // candidates touching at the build: the first ones
  std::size_t touching() const { return end_[0]; }
  // how many of the ordered candidates a step tests when gaps can have closed by closable_m
  std::size_t tested(double closable_m) const {
    const double buckets = closable_m / width_m_;
    return buckets + 1 < kBuckets - 1 ? end_[1 + static_cast<int>(buckets)] : end_[kBuckets - 1];
  }

 private:
  double width_m_ = 1;
  std::uint32_t end_[kBuckets] = {};
};

}  // namespace vd
