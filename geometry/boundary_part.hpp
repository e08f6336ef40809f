// What the flat boundaries (walls, the blade) keep per partition: the candidates listed at
// the rebuild in order of their gap, how many the last step evaluated, the step's batch for
// the contact law and which candidate each of its entries is. Each boundary's Part adds
// what its own motion needs.
#pragma once

#include <cstdint>
#include <vector>

#include "kernel/contact_kernel.hpp"
#include "kernel/gap_buckets.hpp"
#include "kernel/pair_partition.hpp"

namespace vd {

template <class Candidate, class Pending>
struct BoundaryPart {
  std::vector<Candidate> list;  // in order of gap at the build (the boundary's rebuild())
  GapBuckets gaps;
  std::size_t tested = 0;     // candidates evaluated at the last step: list[0, tested)
  std::uint64_t contacts = 0;  // of those, touching
  FlatContacts batch;
  std::vector<Pending> pending;
};

// the touching contacts of the last step over all partitions
template <class Part>
std::uint64_t contacts_last_step(const Part (&parts)[kPartitions]) {
  std::uint64_t n = 0;
  for (const Part& part : parts) n += part.contacts;
  return n;
}

}  // namespace vd
