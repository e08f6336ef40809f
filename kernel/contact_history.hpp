// Tangential shear history of touching pairs, in a compact open-addressing hash table.
//
// Keyed by the ordered pair of permanent ids (never by slot), so neither a neighbour-list
// rebuild nor a Morton re-sort can lose or misattribute a history. Linear probing over a
// power-of-two table, with a real 64-bit mixer: keys built from increasing ids cluster
// badly under identity hashing. Deletion shifts entries back instead of leaving tombstones,
// so a long run does not fill the table with dead slots.
//
// Between rebuilds the engine keeps the shears in arrays aligned with its neighbour rows;
// this table carries the touching pairs' shears across each rebuild and Morton sort, and holds
// them in checkpoints and snapshots. Each entry carries the step at which its contact was
// last seen; a contact is continuous only if it was seen at the previous step: touch()
// restarts the shear of a pair that separated and touched again (LAMMPS: history is born at
// first overlap and dies at separation), and sweep() drops what was not seen at a step.
#pragma once

#include <cstdint>
#include <vector>

#include "kernel/vec3.hpp"

namespace vd {

using PairKey = std::uint64_t;

// the ordered pair (lo, hi) of two ids; also used with wall-contact ids in the high word
inline PairKey pair_key(std::uint32_t a, std::uint32_t b) {
  const std::uint32_t lo = a < b ? a : b, hi = a < b ? b : a;
  return (static_cast<std::uint64_t>(hi) << 32) | lo;
}

class ContactHistory {
 public:
  struct Entry {
    PairKey key;
    std::uint64_t last_step;
    Vec3 shear;
  };

  explicit ContactHistory(std::size_t initial_capacity = 64);

  // the shear of key's contact at `step`: the stored one if the contact was seen at step - 1
  // (or already at this step), else a fresh zero. Marks it seen at `step`. The reference is
  // valid until the next insertion.
  Vec3& touch(PairKey key, std::uint64_t step);
  const Vec3* find(PairKey key) const;
  bool erase(PairKey key);
  // drops every entry not touched at `step`
  void sweep(std::uint64_t step);
  void clear();

  std::size_t size() const { return size_; }
  std::size_t capacity() const { return slots_.size(); }
  // all live entries, in table order (for checkpoints and tests)
  std::vector<Entry> entries() const;

  static std::uint64_t mix(std::uint64_t k) {  // splitmix64 finaliser
    k ^= k >> 30; k *= 0xbf58476d1ce4e5b9ULL;
    k ^= k >> 27; k *= 0x94d049bb133111ebULL;
    k ^= k >> 31;
    return k;
  }

 private:
  static constexpr PairKey kEmpty = ~PairKey{0};  // (hi, lo) = (2^32-1, 2^32-1) never occurs
  std::size_t home(PairKey key) const { return mix(key) & (slots_.size() - 1); }
  void grow();

  std::vector<Entry> slots_;
  std::vector<PairKey> dead_;  // scratch of sweep()
  std::size_t size_ = 0;
};

}  // namespace vd
