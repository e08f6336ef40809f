#include "kernel/neighbor_list.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace vd {

namespace {
// spreads the low 21 bits of v so that two zero bits separate each
std::uint64_t spread3(std::uint64_t v) {
  v &= 0x1fffff;
  v = (v | v << 32) & 0x1f00000000ffffULL;
  v = (v | v << 16) & 0x1f0000ff0000ffULL;
  v = (v | v << 8) & 0x100f00f00f00f00fULL;
  v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
  v = (v | v << 2) & 0x1249249249249249ULL;
  return v;
}
}  // namespace

std::uint64_t morton_code(std::uint32_t ix, std::uint32_t iy, std::uint32_t iz) {
  return spread3(ix) | spread3(iy) << 1 | spread3(iz) << 2;
}

void NeighborList::bin(const GrainState& g, double skin_m, double x_boundary_m) {
  const std::size_t n = g.size();
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  double r_max = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double p[3] = {g.x[i], g.y[i], g.z[i]};
    for (int d = 0; d < 3; ++d) { lo[d] = std::min(lo[d], p[d]); hi[d] = std::max(hi[d], p[d]); }
    r_max = std::max(r_max, g.radius_m[i]);
  }
  if (n == 0) { lo[0] = lo[1] = lo[2] = hi[0] = hi[1] = hi[2] = 0; }
  cell_m_ = 2 * r_max + skin_m;
  // a grain far away must not blow the grid up: keep at most ~8 cells per grain
  const double max_cells = std::max<double>(64.0, 8.0 * n);
  for (;;) {
    double cells = 1;
    for (int d = 0; d < 3; ++d) cells *= std::floor((hi[d] - lo[d]) / cell_m_) + 1;
    if (cells <= max_cells) break;
    cell_m_ *= 1.25;
  }
  if (std::isfinite(x_boundary_m) && x_boundary_m > lo[0] && x_boundary_m <= hi[0])
    lo[0] = x_boundary_m - std::ceil((x_boundary_m - lo[0]) / cell_m_) * cell_m_;
  std::size_t total = 1;
  for (int d = 0; d < 3; ++d) {
    origin_[d] = lo[d];
    dims_[d] = static_cast<int>(std::floor((hi[d] - lo[d]) / cell_m_)) + 1;
    total *= dims_[d];
  }
  cell_of_.resize(n);
  cell_start_.assign(total + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const double p[3] = {g.x[i], g.y[i], g.z[i]};
    int c[3];
    for (int d = 0; d < 3; ++d)
      c[d] = std::min(dims_[d] - 1, static_cast<int>((p[d] - origin_[d]) / cell_m_));
    cell_of_[i] = static_cast<std::uint32_t>((c[2] * dims_[1] + c[1]) * dims_[0] + c[0]);
    ++cell_start_[cell_of_[i] + 1];
  }
  std::partial_sum(cell_start_.begin(), cell_start_.end(), cell_start_.begin());
  cell_grains_.resize(n);
  order_of_.resize(n);
  std::vector<std::uint32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
  for (std::size_t i = 0; i < n; ++i) {
    order_of_[i] = fill[cell_of_[i]]++;
    cell_grains_[order_of_[i]] = static_cast<std::uint32_t>(i);
  }
}

std::vector<std::uint32_t> NeighborList::morton_permutation(const GrainState& g, double skin_m, double grain_work) {
  // The two halves across x first, then Morton order within each: the two threads'
  // partitions meet on a vertical plane, the smallest cut through a wide, shallow bed. The
  // plane is the median in x of the work (a grain weighing grain_work plus the neighbours
  // it scans), and the grid is laid so that a column boundary falls on it: the bounding
  // box's middle is not the bed's, nor is the work's (the half list puts the pairs across
  // the plane under the left grains), and whole columns are 7 % of the work at N = 2600.
  // The two columns of cells next to the plane come last in the left half and first in the
  // right: the half stencil makes each partition read the other's column next to the plane
  // every step (the row above and the layer above reach one column back), and packed
  // together those grains fill few cache lines (scattered, they made every step pull ~400
  // lines across cores).
  bin(g, skin_m);
  const std::size_t n = g.size();
  double x_cut = NAN;
  if (n > 1) {
    const std::vector<double> scans = scans_per_grain();
    std::vector<std::uint32_t> by_x(n);
    std::iota(by_x.begin(), by_x.end(), 0u);
    std::sort(by_x.begin(), by_x.end(), [&](auto a, auto b) { return g.x[a] != g.x[b] ? g.x[a] < g.x[b] : g.id[a] < g.id[b]; });
    double total = 0;
    for (double s : scans) total += grain_work + s;
    // the cut goes after the grain that takes the work on its left past half
    double left_work = 0;
    std::size_t k = 0;
    while (k + 1 < n && left_work + grain_work + scans[by_x[k]] < 0.5 * total) left_work += grain_work + scans[by_x[k++]];
    x_cut = 0.5 * (g.x[by_x[k]] + g.x[by_x[std::min(k + 1, n - 1)]]);
  }
  bin(g, skin_m, x_cut);
  const auto mid = std::isfinite(x_cut) ? static_cast<std::uint32_t>(std::lround((x_cut - origin_[0]) / cell_m_))
                                        : static_cast<std::uint32_t>(dims_[0] / 2);
  std::vector<std::uint64_t> code(n);
  std::size_t left = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t c = cell_of_[i];
    const std::uint32_t ix = c % dims_[0], iy = (c / dims_[0]) % dims_[1], iz = c / (dims_[0] * dims_[1]);
    // left: its last column goes last; right: its first column first (beyond = 1 sorts later)
    const std::uint64_t right = ix >= mid, beyond = right ? ix > mid : ix + 1 == mid;
    code[i] = right << 63 | beyond << 62 | morton_code(ix, iy, iz);
    left += !right;
  }
  std::vector<std::uint32_t> perm(n);
  std::iota(perm.begin(), perm.end(), 0u);
  // ties within a cell broken by permanent id: the order then depends on the positions
  // alone, not on the slots before the sort, so a run resumed from a checkpoint (grains in id
  // order) sorts exactly as the run that wrote it
  std::sort(perm.begin(), perm.end(), [&](auto a, auto b) {
    return code[a] != code[b] ? code[a] < code[b] : g.id[a] < g.id[b];
  });
  left_half_ = left;
  return perm;
}

// Half stencil: a pair is found from the grain that comes first in cell order, once. The
// cells of a row are contiguous in that order, so each stretch is one range of cell_grains_:
// the rest of i's own cell with the next cell of its row, then the row above (y + 1), then
// the three rows of the layer above (z + 1).
template <class Scan>
void NeighborList::half_stencil(std::size_t i, Scan&& scan) const {
  const std::uint32_t c = cell_of_[i];
  const int cx = c % dims_[0], cy = (c / dims_[0]) % dims_[1], cz = c / (dims_[0] * dims_[1]);
  const auto row_range = [&](int y, int z, int x_lo, int x_hi) {
    const std::size_t row = (static_cast<std::size_t>(z) * dims_[1] + y) * dims_[0];
    return std::pair{cell_start_[row + std::max(x_lo, 0)], cell_start_[row + std::min(x_hi, dims_[0] - 1) + 1]};
  };
  scan(order_of_[i] + 1, row_range(cy, cz, cx, cx + 1).second);
  if (cy + 1 < dims_[1]) {
    const auto [k0, k1] = row_range(cy + 1, cz, cx - 1, cx + 1);
    scan(k0, k1);
  }
  if (cz + 1 < dims_[2])
    for (int y = std::max(cy - 1, 0); y <= std::min(cy + 1, dims_[1] - 1); ++y) {
      const auto [k0, k1] = row_range(y, cz + 1, cx - 1, cx + 1);
      scan(k0, k1);
    }
}

std::vector<double> NeighborList::scans_per_grain() const {
  std::vector<double> out(cell_of_.size());
  for (std::size_t i = 0; i < out.size(); ++i) {
    half_stencil(i, [&](std::uint32_t k0, std::uint32_t k1) { out[i] += k1 - k0; });
    const std::uint32_t c = cell_of_[i];
    const double in_cell = cell_start_[c + 1] - cell_start_[c] - 1.0;
    out[i] += 0.5 * in_cell - (cell_start_[c + 1] - order_of_[i] - 1.0);  // own cell: shared evenly
  }
  return out;
}

// Without a branch on the distance (a quarter of the scanned grains become candidates, in
// no order the predictor learns): each scanned j is written and kept only if within reach.
void NeighborList::rows(const GrainState& g, double skin_m, const SlotRanges& ranges,
                        PairRows& out) const {
  out.first.clear();
  out.i.clear();
  std::size_t count = 0;
  for (const auto& [i0, i1] : ranges) {
    for (std::size_t i = i0; i < i1; ++i) {
      out.first.push_back(static_cast<std::uint32_t>(count));
      std::pair<std::uint32_t, std::uint32_t> stretches[5];
      int n_stretches = 0;
      std::size_t scanned = 0;
      half_stencil(i, [&](std::uint32_t k0, std::uint32_t k1) {
        stretches[n_stretches++] = {k0, k1};
        scanned += k1 - k0;
      });
      if (out.j.size() < count + scanned) out.j.resize(2 * (count + scanned));
      std::uint32_t* __restrict js = out.j.data();
      const double xi = g.x[i], yi = g.y[i], zi = g.z[i], ri = g.radius_m[i] + skin_m;
      for (int s = 0; s < n_stretches; ++s)
        for (std::uint32_t k = stretches[s].first; k < stretches[s].second; ++k) {
          const std::uint32_t j = cell_grains_[k];
          const double dx = xi - g.x[j], dy = yi - g.y[j], dz = zi - g.z[j];
          const double cut = ri + g.radius_m[j];
          js[count] = j;
          count += dx * dx + dy * dy + dz * dz < cut * cut;
        }
      out.i.resize(count, static_cast<std::uint32_t>(i));
    }
  }
  out.j.resize(count);
  out.first.push_back(static_cast<std::uint32_t>(count));
}

void NeighborList::build(GrainState& g, double skin_m) {
  bin(g, skin_m);
  PairRows all;
  rows(g, skin_m, {{0, g.size()}}, all);
  first_ = std::move(all.first);
  neighbors_ = std::move(all.j);
  for (std::size_t i = 0; i < g.size(); ++i) {
    g.x_built[i] = g.x[i]; g.y_built[i] = g.y[i]; g.z_built[i] = g.z[i];
  }
}

}  // namespace vd
