// The edit that the checkpoint fuzz targets apply to a saved state: the input is a list of
// (index, value) pairs, each overwriting one number of the parts laid end to end or, past
// their end, resizing one part (longer or shorter). Index is the input's index width.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

template <class Index>
void apply_part_edits(const std::uint8_t* data, std::size_t size, const std::vector<std::vector<double>*>& parts) {
  constexpr std::size_t kPair = sizeof(Index) + sizeof(double);
  for (std::size_t k = 0; k + kPair <= size; k += kPair) {
    Index index;
    double value;
    std::memcpy(&index, data + k, sizeof index);
    std::memcpy(&value, data + k + sizeof index, sizeof value);
    std::size_t i = index;
    bool done = false;
    for (std::vector<double>* p : parts) {
      if (i < p->size()) {
        (*p)[i] = value;
        done = true;
        break;
      }
      i -= p->size();
    }
    if (!done) {
      std::vector<double>& p = *parts[index % parts.size()];
      p.resize((index / parts.size()) % (2 * p.size() + 2), value);
    }
  }
}
