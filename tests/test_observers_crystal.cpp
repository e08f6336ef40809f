// crystal_order: the harmonics against std::sph_legendre, perfect FCC and HCP blocks (the
// known q6 of their 12-neighbour shells), a rotated and a shaken FCC block, and gases.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "observables/crystal_order.hpp"

#include "tests/observer_test_util.hpp"

namespace vd {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kD = 0.004;  // grain diameter, m

struct Cloud {
  std::vector<double> x, y, z, r;
  void push(double a, double b, double c) {
    x.push_back(a);
    y.push_back(b);
    z.push_back(c);
    r.push_back(kD / 2);
  }
  CrystalOrder order(const CrystalOrderParams& p = {}) const { return crystal_order(x, y, z, r, p); }
};

Cloud fcc(int cells) {
  const double a = std::sqrt(2.0) * kD;  // cubic cell: nearest neighbours at a / sqrt 2 = d
  const double basis[4][3] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
  Cloud c;
  for (int i = 0; i < cells; ++i)
    for (int j = 0; j < cells; ++j)
      for (int k = 0; k < cells; ++k)
        for (const auto& b : basis) c.push(a * (i + b[0]), a * (j + b[1]), a * (k + b[2]));
  return c;
}

// ABAB stacking of triangular layers, spacing sqrt(2/3) d
Cloud hcp(int n) {
  Cloud c;
  const double h = std::sqrt(2.0 / 3.0) * kD;
  for (int l = 0; l < n; ++l)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const double shift_x = (l % 2) ? 0.5 : 0.0, shift_y = (l % 2) ? std::sqrt(3.0) / 6 : 0.0;
        c.push(kD * (i + 0.5 * (j % 2) + shift_x), kD * (j * std::sqrt(3.0) / 2 + shift_y), h * l);
      }
  return c;
}

// grains at least `margin` inside the bounding box: their full neighbour shell is present
std::vector<std::size_t> interior(const Cloud& c, double margin) {
  const auto [x0, x1] = std::minmax_element(c.x.begin(), c.x.end());
  const auto [y0, y1] = std::minmax_element(c.y.begin(), c.y.end());
  const auto [z0, z1] = std::minmax_element(c.z.begin(), c.z.end());
  std::vector<std::size_t> in;
  for (std::size_t i = 0; i < c.x.size(); ++i)
    if (c.x[i] > *x0 + margin && c.x[i] < *x1 - margin && c.y[i] > *y0 + margin &&
        c.y[i] < *y1 - margin && c.z[i] > *z0 + margin && c.z[i] < *z1 - margin)
      in.push_back(i);
  return in;
}

TEST(CrystalOrder, HarmonicsMatchStdSphLegendre) {
  double worst = 0, worst_sum = 0;
  for (double theta = 0; theta <= kPi + 1e-12; theta += kPi / 37) {
    for (double phi = -kPi; phi < kPi; phi += 2 * kPi / 23) {
      const double x = std::sin(theta) * std::cos(phi), y = std::sin(theta) * std::sin(phi),
                   z = std::cos(theta);
      const Harmonics6 y6 = spherical_harmonics_6(x, y, z);
      double sum = std::norm(y6[0]);
      for (int m = 0; m <= 6; ++m) {
        // std::sph_legendre(l, m, theta) is Y_lm(theta, 0) with the Condon-Shortley phase
        const double ref = std::sph_legendre(6, m, theta);
        worst = std::max(worst, std::abs(y6[m] - std::polar(ref, m * phi)));
        if (m > 0) sum += 2 * std::norm(y6[m]);
      }
      // addition theorem: sum over m = -6..6 of |Y_6m|^2 = 13 / (4 pi)
      worst_sum = std::max(worst_sum, std::fabs(sum - 13 / (4 * kPi)));
    }
  }
  ::testing::Test::RecordProperty("harmonics_worst_abs_error", sci(worst));
  EXPECT_LT(worst, 1e-13);
  EXPECT_LT(worst_sum, 1e-13);
}

void expect_perfect(const Cloud& c, double q6_known, const char* name) {
  const CrystalOrder o = c.order();
  const auto in = interior(c, 1.5 * kD);
  ASSERT_GT(in.size(), 100u) << name;
  double worst = 0;
  std::size_t crystalline = 0;
  for (std::size_t i : in) {
    EXPECT_EQ(o.neighbours[i], 12) << name << " grain " << i;
    EXPECT_EQ(o.connections[i], 12) << name << " grain " << i;
    worst = std::max(worst, std::fabs(o.q6[i] - q6_known));
    crystalline += o.crystalline[i];
  }
  ::testing::Test::RecordProperty(std::string(name) + "_q6_worst_abs_error", sci(worst));
  ::testing::Test::RecordProperty(std::string(name) + "_overall_fraction", sci(o.crystalline_fraction));
  EXPECT_LT(worst, 1e-6) << name;  // the known values carry 6 digits
  EXPECT_EQ(crystalline, in.size()) << name;
  EXPECT_GT(o.crystalline_fraction, 0.5) << name;  // the surface layers have fewer links
}

// q6 of the 12-neighbour shells: FCC 0.574524, HCP 0.484762 (Steinhardt et al. 1983)
TEST(CrystalOrder, PerfectFcc) { expect_perfect(fcc(8), 0.574524, "fcc"); }
TEST(CrystalOrder, PerfectHcp) { expect_perfect(hcp(12), 0.484762, "hcp"); }

// q6 is rotation invariant: a rotated block gives the same q6 and the same crystallinity.
TEST(CrystalOrder, RotatedFccIsUnchanged) {
  const Cloud c = fcc(6);
  Cloud rot;
  const double a = 0.7, b = -1.1, g = 2.3;  // z-y-z Euler angles
  const double ca = std::cos(a), sa = std::sin(a), cb = std::cos(b), sb = std::sin(b),
               cg = std::cos(g), sg = std::sin(g);
  const double R[3][3] = {{ca * cb * cg - sa * sg, -ca * cb * sg - sa * cg, ca * sb},
                          {sa * cb * cg + ca * sg, -sa * cb * sg + ca * cg, sa * sb},
                          {-sb * cg, sb * sg, cb}};
  for (std::size_t i = 0; i < c.x.size(); ++i) {
    const double p[3] = {c.x[i], c.y[i], c.z[i]};
    rot.push(R[0][0] * p[0] + R[0][1] * p[1] + R[0][2] * p[2],
             R[1][0] * p[0] + R[1][1] * p[1] + R[1][2] * p[2],
             R[2][0] * p[0] + R[2][1] * p[1] + R[2][2] * p[2]);
  }
  const CrystalOrder o = c.order(), q = rot.order();
  for (std::size_t i = 0; i < c.x.size(); ++i) {
    EXPECT_NEAR(o.q6[i], q.q6[i], 1e-12);
    EXPECT_EQ(o.crystalline[i], q.crystalline[i]);
  }
}

// Shaken by 3 % of a diameter: the interior stays crystalline.
TEST(CrystalOrder, ShakenFccStaysCrystalline) {
  Cloud c = fcc(8);
  std::mt19937_64 rng(61);
  std::normal_distribution<double> g(0.0, 0.03 * kD);
  for (std::size_t i = 0; i < c.x.size(); ++i) {
    c.x[i] += g(rng);
    c.y[i] += g(rng);
    c.z[i] += g(rng);
  }
  const CrystalOrder o = c.order();
  const auto in = interior(c, 1.5 * kD);
  double frac = 0;
  for (std::size_t i : in) frac += o.crystalline[i];
  frac /= in.size();
  ::testing::Test::RecordProperty("shaken_interior_fraction", sci(frac));
  EXPECT_GT(frac, 0.95);
}

// Gases: Poisson points (overlaps allowed) and a random sequential packing at phi = 0.3.
TEST(CrystalOrder, RandomGasIsNotCrystalline) {
  std::mt19937_64 rng(62);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double box = 14 * kD;
  Cloud poisson, rsa;
  for (int i = 0; i < 2500; ++i) poisson.push(box * u(rng), box * u(rng), box * u(rng));
  const double v_grain = kPi / 6 * kD * kD * kD;
  const auto target = static_cast<std::size_t>(0.3 * box * box * box / v_grain);
  while (rsa.x.size() < target) {
    const double p[3] = {box * u(rng), box * u(rng), box * u(rng)};
    bool free = true;
    for (std::size_t j = 0; j < rsa.x.size() && free; ++j) {
      const double dx = p[0] - rsa.x[j], dy = p[1] - rsa.y[j], dz = p[2] - rsa.z[j];
      free = dx * dx + dy * dy + dz * dz >= kD * kD;
    }
    if (free) rsa.push(p[0], p[1], p[2]);
  }
  const double fp = poisson.order().crystalline_fraction, fr = rsa.order().crystalline_fraction;
  ::testing::Test::RecordProperty("poisson_fraction", sci(fp));
  ::testing::Test::RecordProperty("rsa_fraction", sci(fr));
  EXPECT_LT(fp, 0.02);
  EXPECT_LT(fr, 0.02);
}

// The GrainState overload reports by permanent id, whatever the slot order.
TEST(CrystalOrder, GrainStateResultsAreById) {
  const Cloud c = fcc(5);
  GrainState g;
  for (std::size_t i = 0; i < c.x.size(); ++i) g.add(c.x[i], c.y[i], c.z[i], kD / 2, 2.7e-4, 0);
  std::vector<std::uint32_t> perm(g.size());
  for (std::size_t i = 0; i < perm.size(); ++i) perm[i] = static_cast<std::uint32_t>(i);
  std::mt19937_64 rng(63);
  std::shuffle(perm.begin(), perm.end(), rng);
  g.permute(perm);
  const CrystalOrder by_index = c.order(), by_id = crystal_order(g);
  for (std::size_t id = 0; id < c.x.size(); ++id) {
    EXPECT_NEAR(by_id.q6[id], by_index.q6[id], 1e-13);
    EXPECT_EQ(by_id.neighbours[id], by_index.neighbours[id]);
    EXPECT_EQ(by_id.crystalline[id], by_index.crystalline[id]);
  }
  EXPECT_EQ(by_id.crystalline_fraction, by_index.crystalline_fraction);
}

// The cutoff is in diameters: at 1.45 the six second neighbours of FCC (sqrt 2 d) enter.
TEST(CrystalOrder, CutoffIsInDiameters) {
  const Cloud c = fcc(6);
  CrystalOrderParams p;
  p.cutoff = 1.45;
  const CrystalOrder o = c.order(p);
  for (std::size_t i : interior(c, 2 * kD)) EXPECT_EQ(o.neighbours[i], 18);
}

}  // namespace
}  // namespace vd
