#include "observables/crystal_order.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace vd {
namespace {

// (-1)^m N_6m, N_lm = sqrt((2l+1)/(4 pi) (l-m)!/(l+m)!), and the /16 of P_6
std::array<double, 7> signed_norms() {
  std::array<double, 7> c{};
  double ratio = 1;  // (6-m)!/(6+m)!
  for (int m = 0; m <= 6; ++m) {
    if (m > 0) ratio /= static_cast<double>((6 - m + 1) * (6 + m));
    c[m] = (m % 2 ? -1.0 : 1.0) * std::sqrt(13.0 / (4 * std::numbers::pi) * ratio) / 16.0;
  }
  return c;
}

void check(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("crystal_order: " + what);
}

}  // namespace

Harmonics6 spherical_harmonics_6(double x, double y, double z) {
  static const std::array<double, 7> c = signed_norms();
  const double z2 = z * z;
  // 16 d^m P_6/dz^m
  const double d[7] = {((231 * z2 - 315) * z2 + 105) * z2 - 5,
                       ((1386 * z2 - 1260) * z2 + 210) * z,
                       (6930 * z2 - 3780) * z2 + 210,
                       (27720 * z2 - 7560) * z,
                       83160 * z2 - 7560,
                       166320 * z,
                       166320};
  Harmonics6 y6;
  std::complex<double> power = 1;  // (x + i y)^m
  for (int m = 0; m <= 6; ++m) {
    y6[m] = c[m] * d[m] * power;
    power *= std::complex<double>(x, y);
  }
  return y6;
}

CrystalOrder crystal_order(std::span<const double> x, std::span<const double> y,
                           std::span<const double> z, std::span<const double> radius_m,
                           const CrystalOrderParams& p) {
  const std::size_t n = x.size();
  check(y.size() == n && z.size() == n && radius_m.size() == n, "arrays of unequal length");
  check(p.cutoff > 0, "cutoff = " + std::to_string(p.cutoff) + ": must be > 0");
  CrystalOrder out;
  out.q6.assign(n, 0.0);
  out.neighbours.assign(n, 0);
  out.connections.assign(n, 0);
  out.crystalline.assign(n, 0);
  if (n == 0) return out;

  // cell list over the bounding box; the side is at least the largest pair cutoff
  double lo[3] = {x[0], y[0], z[0]}, hi[3] = {x[0], y[0], z[0]}, r_max = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double q[3] = {x[i], y[i], z[i]};
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], q[a]);
      hi[a] = std::max(hi[a], q[a]);
    }
    check(radius_m[i] > 0, "radius of grain " + std::to_string(i) + " is not > 0");
    r_max = std::max(r_max, radius_m[i]);
  }
  double side = 2 * p.cutoff * r_max;
  int dims[3];
  for (;;) {  // a stray far grain must not make the grid huge: coarsen instead
    double cells = 1;
    for (int a = 0; a < 3; ++a) {
      dims[a] = std::max(1, static_cast<int>((hi[a] - lo[a]) / side));
      cells *= dims[a];
    }
    if (cells <= 8.0 * static_cast<double>(n) + 64) break;
    side *= 1.5;
  }
  double inv[3];
  for (int a = 0; a < 3; ++a) inv[a] = dims[a] / std::max(hi[a] - lo[a], side);
  auto cell_coord = [&](double v, int a) {
    return std::min(dims[a] - 1, static_cast<int>((v - lo[a]) * inv[a]));
  };
  const std::size_t n_cells = static_cast<std::size_t>(dims[0]) * dims[1] * dims[2];
  std::vector<std::uint32_t> start(n_cells + 1, 0), order(n), cell(n);
  for (std::size_t i = 0; i < n; ++i) {
    cell[i] = static_cast<std::uint32_t>(
        (static_cast<std::size_t>(cell_coord(z[i], 2)) * dims[1] + cell_coord(y[i], 1)) * dims[0] +
        cell_coord(x[i], 0));
    ++start[cell[i] + 1];
  }
  for (std::size_t c = 0; c < n_cells; ++c) start[c + 1] += start[c];
  {
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < n; ++i) order[fill[cell[i]]++] = static_cast<std::uint32_t>(i);
  }

  // neighbours (CSR) and the q6m sums
  std::vector<std::uint32_t> first(n + 1, 0), nb;
  std::vector<Harmonics6> q(n, Harmonics6::Zero());
  for (std::size_t i = 0; i < n; ++i) {
    first[i] = static_cast<std::uint32_t>(nb.size());
    const int cx = cell_coord(x[i], 0), cy = cell_coord(y[i], 1), cz = cell_coord(z[i], 2);
    for (int kz = std::max(0, cz - 1); kz <= std::min(dims[2] - 1, cz + 1); ++kz)
      for (int ky = std::max(0, cy - 1); ky <= std::min(dims[1] - 1, cy + 1); ++ky)
        for (int kx = std::max(0, cx - 1); kx <= std::min(dims[0] - 1, cx + 1); ++kx) {
          const std::size_t c = (static_cast<std::size_t>(kz) * dims[1] + ky) * dims[0] + kx;
          for (std::uint32_t s = start[c]; s < start[c + 1]; ++s) {
            const std::uint32_t j = order[s];
            if (j == i) continue;
            const double dx = x[j] - x[i], dy = y[j] - y[i], dz = z[j] - z[i];
            const double r2 = dx * dx + dy * dy + dz * dz;
            const double rc = p.cutoff * (radius_m[i] + radius_m[j]);
            if (!(r2 < rc * rc) || r2 == 0) continue;
            const double inv_r = 1.0 / std::sqrt(r2);
            q[i] += spherical_harmonics_6(dx * inv_r, dy * inv_r, dz * inv_r);
            nb.push_back(j);
          }
        }
  }
  first[n] = static_cast<std::uint32_t>(nb.size());

  // a sum over m = -6..6 of a real part, from m = 0..6: the terms of m and -m are equal
  const Eigen::Matrix<double, 7, 1> both_signs = (Eigen::Matrix<double, 7, 1>() << 1, 2, 2, 2, 2, 2, 2).finished();
  // normalise: |q|^2 = sum over m = -6..6 of |q_6m|^2
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t nbi = first[i + 1] - first[i];
    out.neighbours[i] = nbi;
    if (nbi == 0) continue;
    q[i] /= static_cast<double>(nbi);
    const double norm2 = both_signs.dot(q[i].cwiseAbs2());
    out.q6[i] = std::sqrt(4 * std::numbers::pi / 13 * norm2);
    q[i] *= norm2 > 0 ? 1.0 / std::sqrt(norm2) : 0.0;
  }

  std::size_t crystalline = 0;
  for (std::size_t i = 0; i < n; ++i) {
    std::int64_t links = 0;
    for (std::uint32_t s = first[i]; s < first[i + 1]; ++s) {
      // Re(q_i . conj q_j) over m = -6..6
      const double dot = both_signs.dot(q[i].cwiseProduct(q[nb[s]].conjugate()).real());
      if (dot > p.connection_threshold) ++links;
    }
    out.connections[i] = links;
    out.crystalline[i] = links >= p.min_connections ? 1 : 0;
    crystalline += static_cast<std::size_t>(out.crystalline[i]);
  }
  out.crystalline_fraction = static_cast<double>(crystalline) / static_cast<double>(n);
  return out;
}

CrystalOrder crystal_order(const GrainState& g, const CrystalOrderParams& p) {
  const CrystalOrder by_slot =
      crystal_order(std::span<const double>(g.x.data(), g.size()),
                    std::span<const double>(g.y.data(), g.size()),
                    std::span<const double>(g.z.data(), g.size()),
                    std::span<const double>(g.radius_m.data(), g.size()), p);
  CrystalOrder by_id = by_slot;
  for (std::size_t s = 0; s < g.size(); ++s) {
    const GrainId id = g.id[s];
    by_id.q6[id] = by_slot.q6[s];
    by_id.neighbours[id] = by_slot.neighbours[s];
    by_id.connections[id] = by_slot.connections[s];
    by_id.crystalline[id] = by_slot.crystalline[s];
  }
  return by_id;
}

}  // namespace vd
