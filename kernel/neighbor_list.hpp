// Cell list visited in Morton order, and the Verlet half list built from it.
//
// Cells have a side of at least the largest contact distance plus the skin, so a grain's
// candidates lie in the 27 cells around it. The grid spans the grains' bounding box at build
// time (no container needed), and its cell side grows when an escaping grain would make
// the grid too large. morton_permutation() gives the slot order that puts grains of one
// cell, and cells close in space, next to each other in memory.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include "kernel/grains.hpp"

namespace vd {

// ranges [begin, end) of grain slots
using SlotRanges = std::vector<std::pair<std::size_t, std::size_t>>;

// candidates of a set of grains, in compressed rows: the a-th grain of the ranges has the
// candidates j[first[a]] .. j[first[a + 1] - 1]; i[k] repeats the row's grain for each
// candidate k, so that the per-step test runs as one flat loop (short rows of 0-10
// candidates cost a mispredicted loop exit each)
struct PairRows {
  std::vector<std::uint32_t> first, i, j;
};

class NeighborList {
 public:
  // Half list: each pair within R_i + R_j + skin appears once, under the grain that comes
  // first in the cell order of the last bin() (cells, then slots within a cell).
  void build(GrainState& grains, double skin_m);
  // The two halves of a build, for building the rows of several ranges in parallel:
  // bin() once, then rows() for each range (const, so concurrent calls are safe).
  // With x_boundary_m inside the grains' span, the grid is shifted in x so that a boundary
  // between columns of cells lies there.
  void bin(const GrainState& grains, double skin_m, double x_boundary_m = NAN);
  void rows(const GrainState& grains, double skin_m, const SlotRanges& ranges, PairRows& out) const;
  // Permutation (new slot -> old slot) sorting the grains by the Morton code of their cell,
  // within the left and then the right half of the grid, cut where the halves' work is
  // closest to equal, a grain weighing grain_work scanned neighbours plus its own (see the
  // .cpp)
  std::vector<std::uint32_t> morton_permutation(const GrainState& grains, double skin_m, double grain_work);
  // grains in the left half at the last morton_permutation(): they come first
  std::size_t left_half() const { return left_half_; }
  // per slot, how many grains rows() scans for it at the last bin(), the pairs within its
  // own cell shared evenly between the two (which of them scans the other depends on their
  // slots; this count does not): the candidate test's work before the distance cut
  std::vector<double> scans_per_grain() const;

  std::size_t size() const { return neighbors_.size(); }
  // neighbours of slot i: [begin(i), end(i)) into data()
  std::uint32_t begin(std::size_t i) const { return first_[i]; }
  std::uint32_t end(std::size_t i) const { return first_[i + 1]; }
  const std::uint32_t* data() const { return neighbors_.data(); }

 private:
  // calls scan(k0, k1) for the ranges of cell_grains_ that hold i's half-list candidates
  template <class Scan>
  void half_stencil(std::size_t i, Scan&& scan) const;
  // grid
  double origin_[3] = {0, 0, 0};
  double cell_m_ = 0;
  int dims_[3] = {1, 1, 1};
  std::size_t left_half_ = 0;
  std::vector<std::uint32_t> cell_of_;      // per grain
  std::vector<std::uint32_t> cell_start_;   // per cell + 1, counting-sort offsets
  std::vector<std::uint32_t> cell_grains_;  // grains ordered by cell
  std::vector<std::uint32_t> order_of_;     // per grain: its index in cell_grains_
  // list
  std::vector<std::uint32_t> first_, neighbors_;
};

std::uint64_t morton_code(std::uint32_t ix, std::uint32_t iy, std::uint32_t iz);

}  // namespace vd
