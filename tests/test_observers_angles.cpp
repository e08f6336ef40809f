// GrainAngles: rigid and differential rotation (Omega_c, Theta_c and theta_i known in closed
// form, over many turns and through Morton-like re-sorts), and grains at and through the axis.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "observables/angles.hpp"
#include "observables/far_collective.hpp"

#include "tests/observer_test_util.hpp"

namespace vd {
namespace {

constexpr double kPi = std::numbers::pi;

struct Disc {
  std::vector<double> r, phi0, z, w;  // by id: radius, initial angle, height, angular velocity
};

Disc make_disc(std::size_t n, unsigned seed, bool differential) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Disc d;
  for (std::size_t i = 0; i < n; ++i) {
    d.r.push_back(0.005 + 0.04 * u(rng));
    d.phi0.push_back(2 * kPi * u(rng) - kPi);
    d.z.push_back(0.03 * u(rng));
    d.w.push_back(differential ? 1.0 + 4.0 * u(rng) : 3.0);
  }
  return d;
}

GrainState make_grains(const Disc& d) {
  GrainState g;
  for (std::size_t i = 0; i < d.r.size(); ++i) g.add(0, 0, d.z[i], 0.002, 2.7e-4, 0);
  return g;
}

// place every grain (found through slot_of_id) at angle phi0 + w t, velocity w z x r
void place(GrainState& g, const Disc& d, double t, double sign) {
  for (std::size_t id = 0; id < d.r.size(); ++id) {
    const std::uint32_t s = g.slot_of_id[id];
    const double w = sign * d.w[id];
    const double phi = d.phi0[id] + w * t;
    g.x[s] = d.r[id] * std::cos(phi);
    g.y[s] = d.r[id] * std::sin(phi);
    g.vx[s] = -w * g.y[s];
    g.vy[s] = w * g.x[s];
  }
}

void reshuffle(GrainState& g, std::mt19937_64& rng) {
  std::vector<std::uint32_t> perm(g.size());
  for (std::size_t i = 0; i < perm.size(); ++i) perm[i] = static_cast<std::uint32_t>(i);
  std::shuffle(perm.begin(), perm.end(), rng);
  g.permute(perm);
}

void check_rotation(bool differential, double sign) {
  const Disc d = make_disc(200, differential ? 51 : 52, differential);
  GrainState g = make_grains(d);
  GrainAngles ang(0.002);
  std::mt19937_64 rng(53);
  const double dt = 0.05;  // up to 0.25 rad per sample, < pi
  double mean_w = 0;
  for (double w : d.w) mean_w += sign * w / d.w.size();
  double worst_omega = 0, worst_theta_c = 0, worst_theta_i = 0;
  std::vector<double> theta0;
  const int samples = 2000;  // 100 s: 48 to 80 turns
  for (int k = 0; k < samples; ++k) {
    const double t = k * dt;
    if (k % 97 == 13) reshuffle(g, rng);
    place(g, d, t, sign);
    ang.sample(g, t);
    if (k == 0) theta0 = ang.theta_by_id();
    worst_omega = std::max(worst_omega, std::fabs(ang.omega_c() / mean_w - 1));
    worst_theta_c = std::max(worst_theta_c, std::fabs(ang.theta_c() - mean_w * t));
    for (std::size_t id = 0; id < d.r.size(); ++id)
      worst_theta_i = std::max(worst_theta_i,
                               std::fabs(ang.theta_by_id()[id] - theta0[id] - sign * d.w[id] * t));
  }
  ::testing::Test::RecordProperty("omega_c_worst_relative_error", sci(worst_omega));
  ::testing::Test::RecordProperty("theta_c_worst_abs_error", sci(worst_theta_c));
  ::testing::Test::RecordProperty("theta_i_worst_abs_error", sci(worst_theta_i));
  EXPECT_LT(worst_omega, 1e-13);
  EXPECT_LT(worst_theta_c, 1e-11);  // Theta_c reaches 300 to 500 rad
  EXPECT_LT(worst_theta_i, 1e-11);
  EXPECT_GT(std::fabs(ang.theta_c()), 2 * kPi * 40);
}

// Omega_far: the grains in the reach turn at 7 rad/s, the others at 2 rad/s; the collective
// rotation outside the reach is 2 rad/s exactly, whatever the slots' order, and Theta_far its
// integral; the grains crossing the reach's top surface move between the two sets
TEST(FarCollective, LeavesOutTheGrainsInTheProbesReach) {
  Disc d = make_disc(300, 54, false);
  const ProbeReach reach{0.0215, 0.002, 0.025};
  std::vector<char> inside(d.r.size());
  for (std::size_t id = 0; id < d.r.size(); ++id) {
    inside[id] = d.r[id] < reach.r_max_m && d.z[id] > reach.z_lo_m && d.z[id] < reach.z_hi_m;
    d.w[id] = inside[id] ? 7.0 : 2.0;
  }
  const std::size_t n_in = std::count(inside.begin(), inside.end(), 1);
  ASSERT_GT(n_in, 30u);
  ASSERT_LT(n_in, 270u);
  GrainState g = make_grains(d);
  GrainAngles ang(0.002);
  FarCollective far(reach);
  std::mt19937_64 rng(55);
  const double dt = 0.02;
  double worst_omega = 0, worst_theta = 0;
  for (int k = 0; k < 500; ++k) {
    const double t = k * dt;
    if (k % 31 == 7) reshuffle(g, rng);
    place(g, d, t, 1.0);
    ang.sample(g, t);
    far.sample(g, ang.thetadot_by_id(), t);
    worst_omega = std::max(worst_omega, std::fabs(far.omega_far() - 2.0));
    worst_theta = std::max(worst_theta, std::fabs(far.theta_far() - 2.0 * t));
    EXPECT_EQ(far.grains_in_reach(), static_cast<double>(n_in));
  }
  EXPECT_LT(worst_omega, 1e-12);
  EXPECT_LT(worst_theta, 1e-10);
  EXPECT_GT(ang.omega_c(), 2.0 + 1.0);  // the paper's Omega_c is dominated by the stirred grains here
  // lift the grains of the reach above it: every grain now counts
  for (std::size_t id = 0; id < d.r.size(); ++id) g.z[g.slot_of_id[id]] = 0.03;
  ang.sample(g, 500 * dt);
  far.sample(g, ang.thetadot_by_id(), 500 * dt);
  EXPECT_EQ(far.grains_in_reach(), 0.0);
  EXPECT_NEAR(far.omega_far(), ang.omega_c(), 1e-12);
  // the saved state resumes exactly
  std::vector<double> saved;
  far.save(saved);
  FarCollective again(reach);
  flat::Cursor in(saved);
  again.load(in);
  EXPECT_TRUE(in.at_end());
  EXPECT_EQ(again.theta_far(), far.theta_far());
  EXPECT_EQ(again.omega_far(), far.omega_far());
}

TEST(GrainAngles, RigidRotationManyTurns) { check_rotation(false, 1.0); }
TEST(GrainAngles, RigidRotationClockwise) { check_rotation(false, -1.0); }
TEST(GrainAngles, DifferentialRotationManyTurns) { check_rotation(true, 1.0); }

// The state lives by id: Omega_c, Theta_c and every theta_i come out bit for bit the same
// whatever the slot order.
TEST(GrainAngles, IndependentOfSlotOrder) {
  const Disc d = make_disc(300, 54, true);
  GrainState sorted = make_grains(d), shuffled = make_grains(d);
  GrainAngles a(0.002), b(0.002);
  std::mt19937_64 rng(55);
  for (int k = 0; k < 300; ++k) {
    const double t = 0.03 * k;
    reshuffle(shuffled, rng);
    place(sorted, d, t, 1.0);
    place(shuffled, d, t, 1.0);
    a.sample(sorted, t);
    b.sample(shuffled, t);
    ASSERT_EQ(a.omega_c(), b.omega_c());
    ASSERT_EQ(a.theta_c(), b.theta_c());
  }
  EXPECT_EQ(a.theta_by_id(), b.theta_by_id());
  EXPECT_EQ(a.thetadot_by_id(), b.thetadot_by_id());
}

// Inside r_min the angular velocity is (r x v)_z / r_min^2: finite, continuous at r_min,
// zero on the axis; outside it is exact.
TEST(GrainAngles, GuardNearTheAxis) {
  const double r_min = 0.002, v = 0.3;
  EXPECT_EQ(GrainAngles::thetadot(0, 0, v, v, r_min), 0.0);
  EXPECT_DOUBLE_EQ(GrainAngles::thetadot(0.001, 0, 0, v, r_min), 0.001 * v / (r_min * r_min));
  EXPECT_DOUBLE_EQ(GrainAngles::thetadot(0.004, 0, 0, v, r_min), v / 0.004);
  EXPECT_NEAR(GrainAngles::thetadot(r_min * (1 - 1e-12), 0, 0, v, r_min), v / r_min, 1e-9);
  for (double r = 1e-9; r < 0.01; r *= 1.3)
    EXPECT_LE(std::fabs(GrainAngles::thetadot(r, 0, 0, v, r_min)), v / r_min * (1 + 1e-15));
}

// A grain running straight through (almost) the axis: its azimuth turns by ~pi within a
// sample, the wrapped increment keeps theta finite and the jump below pi; Omega_c stays
// bounded by |v| / r_min; a grain sitting on the axis gives 0.
TEST(GrainAngles, GrainCrossingTheAxis) {
  GrainState g;
  g.add(-0.02, 1e-9, 0.01, 0.002, 2.7e-4, 0);  // crosses the axis along +x
  g.add(0.0, 0.0, 0.02, 0.002, 2.7e-4, 0);     // on the axis, at rest
  GrainAngles ang(0.002);
  const double v = 0.5, dt = 1e-3;
  double prev = 0, biggest_step = 0;
  for (int k = 0; k <= 80; ++k) {
    g.x[g.slot_of_id[0]] = -0.02 + v * k * dt + 1e-5;  // never exactly on the axis
    g.vx[g.slot_of_id[0]] = v;
    ang.sample(g, k * dt);
    const double th = ang.theta_by_id()[0];
    ASSERT_TRUE(std::isfinite(th));
    ASSERT_TRUE(std::isfinite(ang.omega_c()));
    EXPECT_LE(std::fabs(ang.omega_c()), v / 0.002);
    if (k > 0) biggest_step = std::max(biggest_step, std::fabs(th - prev));
    prev = th;
    EXPECT_EQ(ang.theta_by_id()[1], 0.0);
    EXPECT_EQ(ang.thetadot_by_id()[1], 0.0);
  }
  EXPECT_LE(biggest_step, kPi);
  EXPECT_GT(biggest_step, 3.0);  // the pass itself: from ~pi to ~0 in one sample
  EXPECT_NEAR(ang.theta_by_id()[0], 0.0, 1e-6);  // started at ~pi above the -x axis, ends near 0
}

TEST(GrainAngles, RejectsAChangedGrainSetAndTimeGoingBack) {
  GrainState g;
  g.add(0.01, 0, 0, 0.002, 2.7e-4, 0);
  GrainAngles ang(0.002);
  ang.sample(g, 0.0);
  EXPECT_THROW(ang.sample(g, 0.0), std::invalid_argument);
  g.add(0.02, 0, 0, 0.002, 2.7e-4, 0);
  EXPECT_THROW(ang.sample(g, 1.0), std::invalid_argument);
  EXPECT_THROW(GrainAngles(0.0), std::invalid_argument);
}

}  // namespace
}  // namespace vd
