// Crystalline order of a snapshot: Steinhardt's q6 and the connection criterion of ten Wolde
// et al. as used by the paper (docs/physics.md: the observables, supplementary "Polidispersity and
// crystallization"):
//   q_6m(i) = (1/N_b) sum_j Y_6m(r_ij hat) over the neighbours j of i,
//   i and j connected when Re(q6_i . conj(q6_j)) / (|q6_i| |q6_j|) > 0.7,
//   i crystalline with >= 6 connections; the scalar q6_i = sqrt(4 pi/13 sum_m |q_6m(i)|^2).
// Neighbours: |r_ij| < cutoff (R_i + R_j), cutoff = 1.4 by default, i.e. 1.4 diameters for
// equal grains (the paper's "1.4 radii" would be inside contact). It sits between the first
// shell of FCC and HCP (1 d) and the second (sqrt 2 d = 1.41 d), so a perfect lattice has
// its 12 neighbours; for polydisperse grains the pair's mean diameter sets the cutoff.
//
// Y_6m is written out: Y_lm = (-1)^m N_lm (d^m P_6 / dz^m)(z) (x + i y)^m for the unit vector
// (x, y, z), the Condon-Shortley phase included and the same as std::sph_legendre's (the
// test checks it). (x + i y)^m stands for sin^m(theta) e^{i m phi}: no trigonometry and no
// pole. Only m = 0..6 is stored: for a real direction q_{6,-m} = (-1)^m conj(q_6m), so the
// sums over -6..6 are the m = 0 term plus twice the real part of the m > 0 terms.
//
// A stateless function of the positions: no save()/load(). Cost: a cell list of side
// 2 cutoff R_max over the grains' bounding box, O(N) (about 27 N rho (2 cutoff R_max)^3
// distance tests and 13 harmonics per neighbour pair): ~1 ms for N = 3000, so it can run
// on snapshots every fraction of a second.
#pragma once

#include <Eigen/Core>

#include <complex>
#include <cstdint>
#include <span>
#include <vector>

#include "kernel/grains.hpp"

namespace vd {

struct CrystalOrderParams {
  double cutoff = 1.4;               // neighbours within cutoff (R_i + R_j)
  double connection_threshold = 0.7; // normalised q6_i . q6_j
  int min_connections = 6;           // crystalline from this many connections
};

struct CrystalOrder {
  std::vector<double> q6;                 // per grain; 0 without neighbours
  std::vector<std::int64_t> neighbours;   // N_b
  std::vector<std::int64_t> connections;
  std::vector<std::int64_t> crystalline;  // 0 or 1
  double crystalline_fraction = 0;
};

// Y_6m for m = 0..6; those of m < 0 follow, Y_6,-m = (-1)^m conj(Y_6m)
using Harmonics6 = Eigen::Matrix<std::complex<double>, 7, 1>;

// Y_6m(unit vector) for m = 0..6
Harmonics6 spherical_harmonics_6(double x, double y, double z);

// per index of the arrays given
CrystalOrder crystal_order(std::span<const double> x, std::span<const double> y,
                           std::span<const double> z, std::span<const double> radius_m,
                           const CrystalOrderParams& params = {});
// per permanent id
CrystalOrder crystal_order(const GrainState& grains, const CrystalOrderParams& params = {});

}  // namespace vd
