// Many grains at once: energy conservation of an elastic granular gas in a box, contact
// histories that survive neighbour-list rebuilds and Morton re-sorts, and the Morton code.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <random>
#include <set>
#include <unordered_set>

#include "scenarios/impact_measurement.hpp"
#include "scenarios/small_scenes.hpp"

namespace vd::testing {
using namespace vd::scenarios;
namespace {

constexpr double kR = kDiameter / 2;

// the six faces of the box [0, L]^3, normals inwards
std::vector<WallShape> box_walls(double L, bool lid = true) {
  std::vector<WallShape> w{PlaneWall{{0, 0, 0}, {0, 0, 1}}, PlaneWall{{0, 0, 0}, {1, 0, 0}},
                           PlaneWall{{L, 0, 0}, {-1, 0, 0}}, PlaneWall{{0, 0, 0}, {0, 1, 0}},
                           PlaneWall{{0, L, 0}, {0, -1, 0}}};
  if (lid) w.push_back(PlaneWall{{0, 0, L}, {0, 0, -1}});
  return w;
}

double plane_distance(const PlaneWall& w, double x, double y, double z) {
  return (x - w.point.x) * w.normal.x + (y - w.point.y) * w.normal.y + (z - w.point.z) * w.normal.z;
}

// Hertz elastic energy of a contact: the work of sqrt(R xi) k_n xi, (2/5) k_n sqrt(R) xi^(5/2)
double hertz_energy(double kn, double r_eff, double xi) {
  return 0.4 * kn * std::sqrt(r_eff) * xi * xi * std::sqrt(xi);
}

// The contacts seen at `step`: a snapshot marks its touching pairs with the current step.
bool is_live(const ContactHistory& h, PairKey key, std::uint64_t step) {
  for (const auto& entry : h.entries())
    if (entry.key == key) return entry.last_step == step;
  return false;
}
std::vector<ContactHistory::Entry> live_entries(const ContactHistory& h, std::uint64_t step) {
  std::vector<ContactHistory::Entry> out;
  for (const auto& entry : h.entries())
    if (entry.last_step == step) out.push_back(entry);
  return out;
}

struct EnergyAudit {
  double total = 0;
  std::size_t pair_contacts = 0, wall_contacts = 0;
};

// Total energy from the state alone, every contact found by brute force over all pairs.
EnergyAudit total_energy(const Engine& e, const std::vector<WallShape>& walls,
                         const ContactCoefficients& gg, const ContactCoefficients& gw) {
  const auto& g = e.grains();
  const Vec3 grav = e.settings().gravity_m_s2;
  EnergyAudit a;
  for (std::size_t i = 0; i < g.size(); ++i) {
    a.total += translational_energy_j(g, i) + rotational_energy_j(g, i);
    a.total -= g.mass_kg[i] * (grav.x * g.x[i] + grav.y * g.y[i] + grav.z * g.z[i]);
    for (std::size_t j = i + 1; j < g.size(); ++j) {
      const double dx = g.x[i] - g.x[j], dy = g.y[i] - g.y[j], dz = g.z[i] - g.z[j];
      const double r_sum = g.radius_m[i] + g.radius_m[j];
      const double r2 = dx * dx + dy * dy + dz * dz;
      if (r2 >= r_sum * r_sum) continue;
      ++a.pair_contacts;
      a.total += hertz_energy(gg.kn_pa, g.radius_m[i] * g.radius_m[j] / r_sum, r_sum - std::sqrt(r2));
    }
    for (const auto& w : walls) {
      const double d = plane_distance(std::get<PlaneWall>(w), g.x[i], g.y[i], g.z[i]);
      if (d >= g.radius_m[i]) continue;
      ++a.wall_contacts;
      a.total += hertz_energy(gw.kn_pa, g.radius_m[i], g.radius_m[i] - d);
    }
  }
  return a;
}

// Velocity Verlet's energy error on one collision (tests/test_two_body.cpp): the energy
// departs from the conserved shadow energy by at most (w dt)^2 / 4 of the collision's normal
// energy, w = pi / t_c (|e - 1| <= (w dt)^2 / 8 in the restitution), during and after it.
double collision_error_bound(double e_normal, double m_eff, double r_eff, double kn) {
  if (e_normal <= 0) return 0;
  const double v = std::sqrt(2 * e_normal / m_eff);
  const double tc = hertz_contact_time(v, r_eff, m_eff, kn);
  return std::pow(M_PI * kDt / tc, 2) / 4 * e_normal;
}

// An elastic, frictionless granular gas: 300 grains at 0.3 m/s in random directions in a
// 20 cm box, gravity off, gamma_n = gamma_t = k_t = 0 (no tangential force, so mu plays no
// part). Each contact onset (a pair or grain-wall contact live now and not at the previous
// step, read from the history tables) is charged the bound above with its normal energy
// 1/2 m_eff v_n^2 + U(xi) at the first overlapping step; the total energy,
// recomputed from positions and velocities, must stay within the sum of the charges so far.
// The bound is per collision and at 1 - 5 collisions per grain it is < 1 % of the energy;
// the gas is dilute for that reason (with gravity on, the grains would rest on the floor in
// long contacts that the per-collision accounting does not cover, and bounce ~20 times).
TEST(ElasticGas, EnergyIsConservedWithinTheVerletBoundPerCollision) {
  const int n = 300;
  const double L = 0.2, speed = 0.3;
  const std::uint64_t steps = 100000;
  ContactCoefficients gg = grain_grain(), gw = grain_wall();
  gg.gamma_n = gg.gamma_t = gg.kt_pa = 0;
  gw.gamma_n = gw.gamma_t = gw.kt_pa = 0;

  std::mt19937_64 rng(12345);
  std::uniform_real_distribution<double> uni(-1, 1);
  std::normal_distribution<double> gauss(0, 1);
  GrainState g;
  const int per_side = static_cast<int>(std::ceil(std::cbrt(n)));
  const double spacing = L / per_side, jitter = 0.45 * (spacing - kDiameter);  // no overlap
  for (int i = 0; i < n; ++i) {
    const int a = i % per_side, b = (i / per_side) % per_side, c = i / (per_side * per_side);
    const auto s = g.add((a + 0.5) * spacing + jitter * uni(rng), (b + 0.5) * spacing + jitter * uni(rng),
                         (c + 0.5) * spacing + jitter * uni(rng), kR, grain_mass(), 0);
    const double vx = gauss(rng), vy = gauss(rng), vz = gauss(rng), norm = std::sqrt(vx * vx + vy * vy + vz * vz);
    g.vx[s] = speed * vx / norm;
    g.vy[s] = speed * vy / norm;
    g.vz[s] = speed * vz / norm;
    g.wx[s] = 20 * gauss(rng);  // spins stay constant without torques, but count in the energy
    g.wy[s] = 20 * gauss(rng);
    g.wz[s] = 20 * gauss(rng);
  }
  CoefficientTable table(1);
  table.set(0, 0, gg);
  Engine e(std::move(g), table, free_space(kDt));
  const auto walls_shapes = box_walls(L);
  auto walls = std::make_shared<Walls>(walls_shapes, Vibration{}, std::vector<ContactCoefficients>{gw});
  e.add_boundary(walls);
  e.compute_forces();
  const EnergyAudit start = total_energy(e, walls_shapes, gg, gw);
  ASSERT_EQ(start.pair_contacts + start.wall_contacts, 0u);
  const double m = grain_mass();

  std::unordered_set<PairKey> seen_pairs, seen_walls, now;
  double bound = 0, worst = 0, worst_ratio = 0;
  std::uint64_t pair_onsets = 0, wall_onsets = 0;
  for (std::uint64_t k = 1; k <= steps; ++k) {
    e.step();
    const auto& s = e.grains();
    now.clear();
    for (const auto& entry : live_entries(e.pair_history(), e.step_index())) {
      now.insert(entry.key);
      if (seen_pairs.count(entry.key)) continue;
      ++pair_onsets;
      const std::size_t i = s.slot_of_id[entry.key & 0xffffffffu], j = s.slot_of_id[entry.key >> 32];
      const double dx = s.x[i] - s.x[j], dy = s.y[i] - s.y[j], dz = s.z[i] - s.z[j];
      const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
      const double vn = ((s.vx[i] - s.vx[j]) * dx + (s.vy[i] - s.vy[j]) * dy + (s.vz[i] - s.vz[j]) * dz) / r;
      const double m_eff = m / 2, r_eff = kR / 2;
      const double en = 0.5 * m_eff * vn * vn + hertz_energy(gg.kn_pa, r_eff, 2 * kR - r);
      bound += collision_error_bound(en, m_eff, r_eff, gg.kn_pa);
    }
    seen_pairs.swap(now);
    now.clear();
    for (const auto& entry : live_entries(walls->history(), e.step_index())) {
      now.insert(entry.key);
      if (seen_walls.count(entry.key)) continue;
      ++wall_onsets;
      const std::size_t i = s.slot_of_id[entry.key & 0xffffffffu];
      const PlaneWall& w = std::get<PlaneWall>(walls_shapes.at((entry.key >> 32) / 2));
      const double vn = s.vx[i] * w.normal.x + s.vy[i] * w.normal.y + s.vz[i] * w.normal.z;
      const double en = 0.5 * m * vn * vn + hertz_energy(gw.kn_pa, kR, kR - plane_distance(w, s.x[i], s.y[i], s.z[i]));
      bound += collision_error_bound(en, m, kR, gw.kn_pa);
    }
    seen_walls.swap(now);
    if (k % 100 == 0) {
      const EnergyAudit a = total_energy(e, walls_shapes, gg, gw);
      // the live contacts are exactly the overlapping pairs: the onsets counted are real
      ASSERT_EQ(a.pair_contacts, live_entries(e.pair_history(), k).size()) << "step " << k;
      ASSERT_EQ(a.wall_contacts, live_entries(walls->history(), k).size()) << "step " << k;
      // plus the roundoff of summing 300 energies, 1e-13 of the total
      const double err = std::abs(a.total - start.total);
      ASSERT_LE(err, bound + 1e-13 * start.total) << "step " << k;
      worst = std::max(worst, err);
      if (bound > 0) worst_ratio = std::max(worst_ratio, err / bound);
    }
  }
  EXPECT_LT(bound, 1e-2 * start.total);  // the bound itself is not vacuous
  // Collisions at the kinetic-theory rate, centres confined to (L - 2R)^3: a grain meets
  // walls at sum_i <|v_i|> / (L - 2R) = (3/2) v / (L - 2R) and other grains at
  // n pi d^2 <|v_1 - v_2|> = n pi d^2 (4/3) v. The relaxation of the single initial speed
  // towards a Maxwellian (-8 % in <|v_i|>) and Poisson noise (3 %, 8 %) are inside the margins.
  const double T = steps * kDt, free_side = L - kDiameter;
  const double expected_wall = n * T * 1.5 * speed / free_side;
  const double expected_pair = 0.5 * n * T * (n / std::pow(free_side, 3)) * M_PI * kDiameter * kDiameter * (4.0 / 3.0) * speed;
  EXPECT_NEAR(wall_onsets / expected_wall, 1.0, 0.25);
  EXPECT_NEAR(pair_onsets / expected_pair, 1.0, 0.4);
  std::printf("elastic gas: E %.5e J, largest |dE| %.2e J (%.1e of E), largest |dE| / bound-so-far %.3f; "
              "final bound %.2e J (%.1e of E); onsets: %llu pair (kinetic %.0f), %llu wall (kinetic %.0f); "
              "builds %llu sorts %llu\n",
              start.total, worst, worst / start.total, worst_ratio, bound, bound / start.total,
              static_cast<unsigned long long>(pair_onsets), expected_pair,
              static_cast<unsigned long long>(wall_onsets), expected_wall,
              static_cast<unsigned long long>(e.counters().list_builds),
              static_cast<unsigned long long>(e.counters().sorts));
}

// ---------------------------------------------------------------------------------------
// Histories across rebuilds and re-sorts.

// largest difference between two runs of the same grains, matched by permanent id
struct RunDifference {
  double position = 0, velocity = 0, spin = 0, force = 0, torque = 0;
};
RunDifference compare_by_id(const Engine& a, const Engine& b) {
  const auto& ga = a.grains();
  const auto& gb = b.grains();
  RunDifference d;
  const auto diff3 = [](double x0, double y0, double z0, double x1, double y1, double z1) {
    return std::sqrt((x0 - x1) * (x0 - x1) + (y0 - y1) * (y0 - y1) + (z0 - z1) * (z0 - z1));
  };
  for (std::size_t id = 0; id < ga.size(); ++id) {
    const std::size_t i = ga.slot_of_id[id], j = gb.slot_of_id[id];
    d.position = std::max(d.position, diff3(ga.x[i], ga.y[i], ga.z[i], gb.x[j], gb.y[j], gb.z[j]));
    d.velocity = std::max(d.velocity, diff3(ga.vx[i], ga.vy[i], ga.vz[i], gb.vx[j], gb.vy[j], gb.vz[j]));
    d.spin = std::max(d.spin, diff3(ga.wx[i], ga.wy[i], ga.wz[i], gb.wx[j], gb.wy[j], gb.wz[j]));
    d.force = std::max(d.force, diff3(ga.fx[i], ga.fy[i], ga.fz[i], gb.fx[j], gb.fy[j], gb.fz[j]));
    d.torque = std::max(d.torque, diff3(ga.tx[i], ga.ty[i], ga.tz[i], gb.tx[j], gb.ty[j], gb.tz[j]));
  }
  return d;
}

double norm(const Vec3& v) { return std::sqrt(dot(v, v)); }

// The step tests only candidates whose gap at the build the grains' displacements since can
// have closed (Engine::order_by_gap). The hardest case for that bound: two grains a little
// under a skin apart at the build (0.45 mm of 0.5) that close it head-on at 0.5 m/s each.
// Each moves 0.225 mm before they touch, below the half skin that triggers a rebuild, so the
// list that must find the contact is the one of the build; the gap closes by the sum of the
// two displacements (a bound of one displacement would miss the contact altogether). The
// contact must begin at the step the analytic approach gives (gap / 1 m/s = 33.3 steps, the
// first overlapping sample at step 34), and the whole collision must be the same as with
// the list rebuilt every step (one pair, the same terms in the same order: equal to the bit).
// grains in free space with the grain-grain coefficients, the list rebuilt at every step
// (every candidate tested: the reference) or by the skin criterion
Engine free_grains_listed(GrainState g, bool rebuild_every_step) {
  EngineSettings s = free_space(kDt);
  s.rebuild_every_step = rebuild_every_step;
  CoefficientTable table(1);
  table.set(0, 0, grain_grain());
  return Engine(std::move(g), table, s);
}

TEST(NeighborList, FarCandidatesAreTestedOnceTheirGapCanHaveClosed) {
  const double gap = 0.45e-3, v = 0.5;
  const auto pair = [&](bool rebuild_every_step) {
    GrainState g;
    g.add(0, 0, 0, kR, grain_mass(), 0);
    g.add(kDiameter + gap, 0, 0, kR, grain_mass(), 0);
    g.vx[0] = v;
    g.vx[1] = -v;
    return free_grains_listed(std::move(g), rebuild_every_step);
  };
  Engine skin = pair(false), every = pair(true);
  std::uint64_t first_contact = 0, builds_then = 0;
  for (std::uint64_t step = 1; step <= 120; ++step) {
    skin.step();
    every.step();
    if (first_contact == 0 && skin.counters().pair_contacts_last_step > 0) {
      first_contact = step;
      builds_then = skin.counters().list_builds;
    }
  }
  EXPECT_EQ(first_contact, 34u);
  EXPECT_EQ(builds_then, 1u);  // no rebuild came to the rescue
  const RunDifference d = compare_by_id(skin, every);
  EXPECT_EQ(d.position, 0.0);
  EXPECT_EQ(d.velocity, 0.0);
  EXPECT_LT(skin.grains().vx[skin.grains().slot_of_id[0]], -0.4);  // they bounced
}

// The near list (Engine::refresh_near) leaves out pairs farther apart than their grains'
// budgets, a few steps at their own speeds. Its hard case is a grain that a collision
// launches at a neighbour it was not listed with: A (id 0) comes at 0.1 m/s onto B (id 1),
// at rest, and B has C (id 2), also at rest, 25 um beyond it, more than B's and C's budgets
// of 4 steps at 0.2 m/s (10.8 um each) but well inside the skin; slowly enough that no
// rebuild of the lists comes before B meets C. B must leave its budget, the lists be made
// again, and B meet C at the same step, with the same forces to the bit, as when every
// candidate is tested at every step (the list rebuilt every step).
TEST(NeighborList, GrainLaunchedByACollisionMeetsAGrainItWasNotListedWith) {
  const auto chain = [&](bool rebuild_every_step) {
    GrainState g;
    g.add(-kDiameter - 1e-5, 0, 0, kR, grain_mass(), 0);
    g.add(0, 0, 0, kR, grain_mass(), 0);
    g.add(kDiameter + 25e-6, 0, 0, kR, grain_mass(), 0);
    g.vx[0] = 0.1;
    return free_grains_listed(std::move(g), rebuild_every_step);
  };
  Engine near = chain(false), every = chain(true);
  const auto touching = [](const Engine& e, GrainId a, GrainId b) {
    return is_live(e.pair_history(), pair_key(a, b), e.step_index());
  };
  std::uint64_t b_meets_c = 0, b_meets_c_every = 0, builds_then = 0, refreshes_then = 0;
  for (std::uint64_t step = 1; step <= 400; ++step) {
    near.step();
    every.step();
    if (!b_meets_c && touching(near, 1, 2)) {
      b_meets_c = step;
      builds_then = near.counters().list_builds;
      refreshes_then = near.counters().near_refreshes;
    }
    if (!b_meets_c_every && touching(every, 1, 2)) b_meets_c_every = step;
  }
  ASSERT_GT(b_meets_c_every, 0u);  // the collision reached C
  EXPECT_EQ(b_meets_c, b_meets_c_every);
  std::printf("B meets C at step %llu; by then lists built %llu times, near lists made %llu times\n",
              static_cast<unsigned long long>(b_meets_c), static_cast<unsigned long long>(builds_then),
              static_cast<unsigned long long>(refreshes_then));
  EXPECT_EQ(builds_then, 1u);  // no rebuild came to the rescue
  EXPECT_GT(refreshes_then, 2u);
  EXPECT_LT(refreshes_then, b_meets_c);  // nor a refresh at every step
  const RunDifference d = compare_by_id(near, every);
  EXPECT_EQ(d.position, 0.0);
  EXPECT_EQ(d.velocity, 0.0);
  EXPECT_GT(near.grains().vx[near.grains().slot_of_id[2]], 0.05);  // C was launched
}

// (a) A long pressed contact that travels. A grain L (id 0) is squeezed 10 um per side
// between two frictional walls y = +-(R - 10 um) and pushed along x at 0.1 m/s by a piston
// grain H (id 1: radius 1.5 mm, 1000 kg, so its motion is fixed by its inertia), offset
// 0.5 mm in y so that the push is oblique and loads the H-L tangential spring; the walls
// resist by sliding friction. Ten grains at rest (radius 1 mm, clear of everything) pin
// the neighbour grid so that the pair moves across its cells and through the Morton order.
// Run once rebuilding the list every step and never sorting, once with the skin criterion
// and a sort at every build. In both, L's force is the sum of the same few terms (one pair,
// two walls); what a sort may change is their order and, with i and j exchanged, the
// operand order of a*b + c*d under FMA contraction: an ulp (1e-16) per term per step. The
// contact is driven and damped, not chaotic, so these add at most linearly: 2e4 steps x 4
// terms x 1.1e-16 = 1e-11; the tolerance 1e-9 leaves 100x. A history lost, reset or taken
// with the wrong sign at a sort changes the shear by its whole size (relative 1).
struct PistonRun {
  Engine engine;
  std::uint64_t steps_without_contact = 0;
  bool higher_id_first = false, lower_id_first = false;  // slot order of the pair seen
};

Engine piston_scene(bool rebuild_every_step, int sort_every_builds) {
  const double r_piston = 1.5e-3, offset_y = 0.5e-3, push = 0.1, overlap = 2e-6;
  const double d = r_piston + kR - overlap;
  GrainState g;
  g.add(std::sqrt(d * d - offset_y * offset_y), 0, 0, kR, grain_mass(), 0);  // L
  g.add(0, offset_y, 0, r_piston, 1e3, 0);                                    // H
  g.vx[0] = g.vx[1] = push;
  for (int k = 0; k < 10; ++k) g.add(-10e-3 + 5e-3 * k, 0, k % 2 ? 8e-3 : -8e-3, 1e-3, grain_mass(), 0);
  EngineSettings s = free_space(kDt);
  s.rebuild_every_step = rebuild_every_step;
  s.sort_every_builds = sort_every_builds;
  CoefficientTable table(1);
  table.set(0, 0, grain_grain());
  Engine e(std::move(g), table, s);
  const double w = kR - 1e-5;
  e.add_boundary(std::make_shared<Walls>(
      std::vector<WallShape>{PlaneWall{{0, -w, 0}, {0, 1, 0}}, PlaneWall{{0, w, 0}, {0, -1, 0}}}, Vibration{},
      std::vector<ContactCoefficients>{grain_wall()}));
  return e;
}

TEST(HistoryAcrossRebuilds, PushedContactMatchesBetweenRebuildEveryStepAndSortEveryBuild) {
  const std::uint64_t steps = 20000;
  PistonRun ref{piston_scene(true, 0)}, sorted{piston_scene(false, 1)};
  const double x_start = ref.engine.grains().x[0];
  for (std::uint64_t k = 0; k < steps; ++k) {
    for (PistonRun* run : {&ref, &sorted}) {
      run->engine.step();
      if (!is_live(run->engine.pair_history(), pair_key(0, 1), run->engine.step_index())) ++run->steps_without_contact;
      const auto& slot = run->engine.grains().slot_of_id;
      (slot[1] < slot[0] ? run->higher_id_first : run->lower_id_first) = true;
    }
  }
  Engine& a = ref.engine;
  Engine& b = sorted.engine;
  // the contact lasted the whole run, across many rebuilds and sorts, in both orders of
  // the pair's slots, while the grains crossed several cells (side 2 R + skin)
  EXPECT_EQ(ref.steps_without_contact, 0u);
  EXPECT_EQ(sorted.steps_without_contact, 0u);
  EXPECT_EQ(a.counters().list_builds, steps + 1);
  EXPECT_EQ(a.counters().sorts, 0u);
  EXPECT_GE(b.counters().list_builds, 50u);
  EXPECT_EQ(b.counters().sorts, b.counters().list_builds);
  EXPECT_TRUE(sorted.higher_id_first && sorted.lower_id_first);
  const double travelled = a.grains().x[a.grains().slot_of_id[0]] - x_start;
  EXPECT_GT(travelled, 2 * (kDiameter + a.settings().skin_m));

  // the stored shear is a real load: its spring carries a good part of the Coulomb limit
  const ContactHistory ha = a.pair_history(), hb = b.pair_history();  // snapshots
  const Vec3* sa = ha.find(pair_key(0, 1));
  const Vec3* sb = hb.find(pair_key(0, 1));
  ASSERT_NE(sa, nullptr);
  ASSERT_NE(sb, nullptr);
  const auto& ga = a.grains();
  const std::size_t piston = ga.slot_of_id[1], grain = ga.slot_of_id[0];
  const double f_ref = std::sqrt(ga.fx[piston] * ga.fx[piston] + ga.fy[piston] * ga.fy[piston] + ga.fz[piston] * ga.fz[piston]);
  const double r_eff = 1.5e-3 * kR / (1.5e-3 + kR);
  const double xi = 1.5e-3 + kR - std::sqrt(std::pow(ga.x[piston] - ga.x[grain], 2) + std::pow(ga.y[piston] - ga.y[grain], 2) +
                                            std::pow(ga.z[piston] - ga.z[grain], 2));
  const double spring = grain_grain().kt_pa * std::sqrt(r_eff * xi) * norm(*sa);
  EXPECT_GT(spring, 0.05 * f_ref);

  const double tol = 1e-9, v = 0.1;
  const RunDifference d = compare_by_id(a, b);
  EXPECT_LE(d.position / kR, tol);
  EXPECT_LE(d.velocity / v, tol);
  EXPECT_LE(d.spin * kR / v, tol);
  EXPECT_LE(d.force / f_ref, tol);
  EXPECT_LE(d.torque / (kR * f_ref), tol);
  EXPECT_LE(norm(*sa - *sb) / norm(*sa), tol);
  std::printf("pushed contact: builds %llu / %llu, sorts %llu, travelled %.1f mm; |F_H| %.3e N, tangential "
              "spring %.3e N; relative differences x %.1e v %.1e w %.1e F %.1e T %.1e shear %.1e (tol %.0e)\n",
              static_cast<unsigned long long>(a.counters().list_builds),
              static_cast<unsigned long long>(b.counters().list_builds),
              static_cast<unsigned long long>(b.counters().sorts), travelled * 1e3, f_ref, spring,
              d.position / kR, d.velocity / v, d.spin * kR / v, d.force / f_ref, d.torque / (kR * f_ref),
              norm(*sa - *sb) / norm(*sa), tol);
}

// (b) A dense settling bed: 100 grains on a loose lattice dropped into a 24 mm box (open top),
// with the docs/physics.md coefficients, sorted at every build against never sorted (same skin, so
// the same builds). Collisions make a bed chaotic: roundoff differences grow by ~e^(500 t),
// so no fixed tolerance holds for long. The yardstick is a twin of the unsorted run with
// every coordinate moved by one ulp: that changes each contact force by ulp(x) / xi ~ 1e-12
// of itself, more than reordering a sum of forces does (one ulp of the force, 1e-16), and the
// dynamics then amplifies both alike. So at every check the sorted run must stay at least as
// close to the unsorted one as the twin is. The run stops while the twin is still within
// 1e-9 m (chaos has not yet erased the comparison); a history lost at a sort would move
// grains by the tangential spring's deflection, ~1e-7 m, at the first sort of a loaded contact.
Engine settling_bed(int sort_every_builds, bool nudge) {
  const int n = 100, per_side = 5;
  const double L = 0.024, spacing = L / per_side;
  std::mt19937_64 rng(2024);
  std::uniform_real_distribution<double> uni(-1, 1);
  GrainState g;
  for (int i = 0; i < n; ++i) {
    const int a = i % per_side, b = (i / per_side) % per_side, c = i / (per_side * per_side);
    g.add((a + 0.5) * spacing + 0.1 * kR * uni(rng), (b + 0.5) * spacing + 0.1 * kR * uni(rng),
          kR + 1e-4 + c * 2.2 * kR + 0.05 * kR * (1 + uni(rng)), kR, grain_mass(), 0);
  }
  if (nudge) {
    for (std::size_t i = 0; i < g.size(); ++i) {
      g.x[i] = std::nextafter(g.x[i], 1.0);
      g.y[i] = std::nextafter(g.y[i], 1.0);
      g.z[i] = std::nextafter(g.z[i], 1.0);
    }
  }
  EngineSettings s = free_space(kDt);
  s.gravity_m_s2 = {0, 0, -9.81};
  s.sort_every_builds = sort_every_builds;
  CoefficientTable table(1);
  table.set(0, 0, grain_grain());
  Engine e(std::move(g), table, s);
  e.add_boundary(std::make_shared<Walls>(box_walls(L, false), Vibration{},
                                         std::vector<ContactCoefficients>{grain_wall()}));
  return e;
}

// largest shear difference over the pairs of a; the pair sets must agree
double history_difference(Engine& a, Engine& b) {
  double d = 0;
  const ContactHistory hb = b.pair_history();
  for (const auto& entry : a.pair_history().entries()) {
    const Vec3* other = hb.find(entry.key);
    if (other == nullptr) return INFINITY;
    d = std::max(d, norm(entry.shear - *other));
  }
  return d;
}

TEST(HistoryAcrossRebuilds, SortedSettlingBedMatchesUnsortedById) {
  Engine unsorted = settling_bed(0, false), sorted = settling_bed(1, false), twin = settling_bed(0, true);
  const int checks = 16, every = 250;  // 4000 steps, 54 ms
  double worst_ratio = 0;
  RunDifference ds, dt;
  for (int c = 0; c < checks; ++c) {
    unsorted.run(every);
    sorted.run(every);
    twin.run(every);
    ds = compare_by_id(unsorted, sorted);
    dt = compare_by_id(unsorted, twin);
    EXPECT_LE(ds.position, dt.position) << "t=" << unsorted.time_s();
    EXPECT_LE(ds.velocity, dt.velocity) << "t=" << unsorted.time_s();
    EXPECT_LE(ds.spin, dt.spin) << "t=" << unsorted.time_s();
    EXPECT_LE(ds.force, dt.force) << "t=" << unsorted.time_s();
    ASSERT_EQ(sorted.pair_history().size(), unsorted.pair_history().size()) << "t=" << unsorted.time_s();
    EXPECT_LE(history_difference(unsorted, sorted), history_difference(unsorted, twin)) << "t=" << unsorted.time_s();
    if (dt.position > 0) worst_ratio = std::max(worst_ratio, ds.position / dt.position);
  }
  ASSERT_LT(dt.position, 1e-9) << "the bed is too chaotic for this horizon";
  EXPECT_GE(sorted.counters().sorts, 10u);
  EXPECT_EQ(sorted.counters().sorts, sorted.counters().list_builds);
  EXPECT_EQ(unsorted.counters().sorts, 0u);
  // a bed has formed: most grains touch another one
  EXPECT_GE(sorted.counters().pair_contacts_last_step, 30u);
  // and the sorts really moved grains: the slot order is no longer the id order
  std::size_t moved = 0;
  for (std::size_t s = 0; s < sorted.grains().size(); ++s) moved += sorted.grains().id[s] != s;
  EXPECT_GT(moved, 50u);
  std::printf("settling bed at %.3f s: %llu sorts, %llu pair contacts, %zu grains off their id slot; "
              "sorted-unsorted dx %.1e m dv %.1e m/s, twin dx %.1e dv %.1e; worst ratio %.2e\n",
              sorted.time_s(), static_cast<unsigned long long>(sorted.counters().sorts),
              static_cast<unsigned long long>(sorted.counters().pair_contacts_last_step), moved,
              ds.position, ds.velocity, dt.position, dt.velocity, worst_ratio);
}

// (c) The stored history of one pair across a forced Morton sort. Grains A (id 0) and B
// (id 1) collide head-on along x (0.2 m/s) while sliding past each other in y (A at -0.05,
// B at +0.05 m/s), the pair drifting at -0.5 m/s; three grains at rest far to the right
// (ids 2-4, at x = 26, 28, 33 mm, apart in y) pin the grid: the sort cuts the halves between 26 and
// 28 mm, whose middle, 27 mm, it makes a boundary between columns of cells (side
// 2 R + skin = 4.5 mm), so that the columns of the pair's half have boundaries at 4.5 mm
// and 0. At the first build both A and B lie in the column above 4.5 mm, so the sort keeps
// A before B; by step 8 B has crossed below 4.5 mm, so a sort puts B first and the pair is
// evaluated from the higher id. The list is rebuilt every
// step in two engines: one sorts at builds 0 and 8, the other only at build 0. After step 8
// the stored shear must be the same: with one pair every expression is merely negated when
// i and j exchange, exact in IEEE arithmetic but for FMA operand order (a few ulps).
Engine sliding_pair(int sort_every_builds) {
  const double drift = -0.5, approach = 0.2, slide = 0.05, overlap = 1e-7;
  GrainState g;
  const double xb = 4.5e-3 + 2e-5;
  g.add(xb + kDiameter - overlap, 0, 0, kR, grain_mass(), 0);  // A
  g.add(xb, 0, 0, kR, grain_mass(), 0);                        // B
  for (double x : {26e-3, 28e-3, 33e-3}) g.add(x, 5 * (x - 26e-3), 0, kR, grain_mass(), 0);  // 10 mm apart at least
  g.vx[0] = drift - approach / 2;
  g.vx[1] = drift + approach / 2;
  g.vy[0] = -slide;
  g.vy[1] = slide;
  EngineSettings s = free_space(kDt);
  s.rebuild_every_step = true;
  s.sort_every_builds = sort_every_builds;
  CoefficientTable table(1);
  table.set(0, 0, grain_grain());
  return Engine(std::move(g), table, s);
}

TEST(HistoryAcrossRebuilds, StoredShearIsUnchangedByAForcedSort) {
  const int sort_step = 8;
  Engine once = sliding_pair(1 << 30), twice = sliding_pair(sort_step);
  once.run(sort_step - 1);
  twice.run(sort_step - 1);
  // before the sort: same order (A first), same history
  ASSERT_LT(twice.grains().slot_of_id[0], twice.grains().slot_of_id[1]);
  ASSERT_TRUE(is_live(twice.pair_history(), pair_key(0, 1), twice.step_index()));
  const Vec3 before = *twice.pair_history().find(pair_key(0, 1));
  // the history is seen from the lower id, A: it integrates g_t = (v_A - v_B)_t, along -y
  EXPECT_LT(before.y, 0.0);
  EXPECT_LT(twice.grains().x[twice.grains().slot_of_id[1]], kDiameter + twice.settings().skin_m);  // B is below 4.5 mm
  once.step();
  twice.step();
  EXPECT_EQ(once.counters().sorts, 1u);
  EXPECT_EQ(twice.counters().sorts, 2u);
  EXPECT_LT(twice.grains().slot_of_id[1], twice.grains().slot_of_id[0]);  // B first now
  EXPECT_LT(once.grains().slot_of_id[0], once.grains().slot_of_id[1]);
  const ContactHistory h1 = once.pair_history(), h2 = twice.pair_history();
  const Vec3* s1 = h1.find(pair_key(0, 1));
  const Vec3* s2 = h2.find(pair_key(1, 0));
  ASSERT_NE(s1, nullptr);
  ASSERT_NE(s2, nullptr);
  ASSERT_TRUE(is_live(twice.pair_history(), pair_key(0, 1), twice.step_index()));  // still touching
  EXPECT_LT(s2->y, 0.0);
  const Vec3 shear_once = *s1, shear_twice = *s2;  // the pointers live until the next insertion
  EXPECT_LE(norm(shear_once - shear_twice), 1e-14 * norm(shear_once));
  // and to the end of the collision: the same spins (they come from the tangential force)
  once.run(40);
  twice.run(40);
  ASSERT_FALSE(is_live(once.pair_history(), pair_key(0, 1), once.step_index()));  // the collision is over
  const RunDifference d = compare_by_id(once, twice);
  const double spin = std::abs(once.grains().wz[once.grains().slot_of_id[0]]);
  EXPECT_GT(spin, 1.0);
  EXPECT_LE(d.spin, 1e-12 * spin);
  EXPECT_LE(d.velocity, 1e-12 * 0.5);
  std::printf("forced sort: shear before (%.3e, %.3e, %.3e), after sort %.3e vs %.3e, rel diff %.1e; final spin %.3f rad/s, diff %.1e\n",
              before.x, before.y, before.z, shear_once.y, shear_twice.y,
              norm(shear_once - shear_twice) / norm(shear_once), spin, d.spin);
}

// ---------------------------------------------------------------------------------------
// 5. Morton codes: bit k of ix, iy, iz goes to bit 3k, 3k + 1, 3k + 2.

std::uint64_t interleave_bit_by_bit(std::uint32_t ix, std::uint32_t iy, std::uint32_t iz) {
  std::uint64_t code = 0;
  for (int k = 0; k < 21; ++k) {
    code |= static_cast<std::uint64_t>((ix >> k) & 1u) << (3 * k);
    code |= static_cast<std::uint64_t>((iy >> k) & 1u) << (3 * k + 1);
    code |= static_cast<std::uint64_t>((iz >> k) & 1u) << (3 * k + 2);
  }
  return code;
}

// The half list holds every pair within R_i + R_j + skin exactly once, against all pairs by
// brute force, in a bed with empty and crowded cells and mixed sizes, and after a re-sort
TEST(NeighborList, HalfListHoldsEveryPairOnce) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0, 1);
  GrainState g;
  for (int k = 0; k < 1200; ++k)
    g.add(0.05 * u(rng), 0.03 * u(rng) * u(rng), 0.02 * u(rng), 0.002 * (0.8 + 0.4 * u(rng)), 1e-4, 0);
  const double skin = 0.5e-3;
  for (int pass = 0; pass < 2; ++pass) {
    NeighborList list;
    if (pass == 1) g.permute(list.morton_permutation(g, skin, 20));
    list.build(g, skin);
    std::set<std::pair<std::uint32_t, std::uint32_t>> found;
    for (std::size_t i = 0; i < g.size(); ++i)
      for (auto k = list.begin(i); k < list.end(i); ++k) {
        const std::uint32_t j = list.data()[k];
        EXPECT_NE(j, i);
        EXPECT_TRUE(found.insert({std::min<std::uint32_t>(i, j), std::max<std::uint32_t>(i, j)}).second) << "twice: " << i << " " << j;
      }
    std::size_t expected = 0;
    for (std::uint32_t i = 0; i < g.size(); ++i)
      for (std::uint32_t j = i + 1; j < g.size(); ++j) {
        const double d2 = std::pow(g.x[i] - g.x[j], 2) + std::pow(g.y[i] - g.y[j], 2) + std::pow(g.z[i] - g.z[j], 2);
        const double cut = g.radius_m[i] + g.radius_m[j] + skin;
        if (d2 < cut * cut) {
          ++expected;
          EXPECT_TRUE(found.count({i, j})) << "missing: " << i << " " << j;
        }
      }
    EXPECT_EQ(found.size(), expected);
    EXPECT_GT(expected, 2000u);
  }
}

TEST(MortonCode, InterleavesTheBitsOfTheThreeIndices) {
  EXPECT_EQ(morton_code(0, 0, 0), 0u);
  EXPECT_EQ(morton_code(1, 0, 0), 1u);
  EXPECT_EQ(morton_code(0, 1, 0), 2u);
  EXPECT_EQ(morton_code(0, 0, 1), 4u);
  EXPECT_EQ(morton_code(1, 1, 1), 7u);
  EXPECT_EQ(morton_code(2, 0, 0), 8u);
  EXPECT_EQ(morton_code(3, 0, 0), 9u);    // bits 0 and 3
  EXPECT_EQ(morton_code(0, 2, 0), 16u);
  EXPECT_EQ(morton_code(0, 0, 2), 32u);
  EXPECT_EQ(morton_code(5, 3, 1), 87u);   // x 101 -> 1 + 64, y 011 -> 2 + 16, z 001 -> 4
  EXPECT_EQ(morton_code(7, 7, 7), 511u);
  // 21 bits per index fill 63 bits; higher index bits are dropped
  EXPECT_EQ(morton_code(0x1fffff, 0, 0), 0x1249249249249249ULL);
  EXPECT_EQ(morton_code(0x1fffff, 0x1fffff, 0x1fffff), 0x7fffffffffffffffULL);
  EXPECT_EQ(morton_code(1u << 21, 1u << 22, 1u << 31), 0u);
  std::mt19937_64 rng(99);
  for (int k = 0; k < 10000; ++k) {
    const auto ix = static_cast<std::uint32_t>(rng() & 0x1fffff), iy = static_cast<std::uint32_t>(rng() & 0x1fffff),
               iz = static_cast<std::uint32_t>(rng() & 0x1fffff);
    ASSERT_EQ(morton_code(ix, iy, iz), interleave_bit_by_bit(ix, iy, iz)) << ix << " " << iy << " " << iz;
  }
}

// morton_permutation on 2000 random grains: a permutation of the slots, by halves and in non-decreasing
// Morton order of the grains' cells (side 2 r_max + skin from the bounding box's corner,
// shifted in x so that a column boundary lies on the cut: 20 mm / 4.5 mm gives 5 or 6 x 5 x 5
// cells, fewer than the 8 per grain at which the grid would coarsen),
// and GrainState::permute carries every per-grain array and the id map along.
TEST(MortonCode, PermutationSortsGrainsByCell) {
  const int n = 2000;
  const double skin = 0.5e-3, side = 0.02;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> uni(0, side);
  GrainState g;
  for (int i = 0; i < n; ++i) {
    const auto s = g.add(uni(rng), uni(rng), uni(rng), kR, grain_mass() * (1 + i), i % 3);
    g.vx[s] = i;  // tags to follow through the permutation
    g.wz[s] = -i;
  }
  NeighborList list;
  // a grain outweighing any neighbour count: the cut halves the grains
  const auto perm = list.morton_permutation(g, skin, 1e12);
  ASSERT_EQ(perm.size(), static_cast<std::size_t>(n));
  std::vector<std::uint32_t> sorted_perm(perm);
  std::sort(sorted_perm.begin(), sorted_perm.end());
  std::vector<std::uint32_t> identity(n);
  std::iota(identity.begin(), identity.end(), 0u);
  EXPECT_EQ(sorted_perm, identity);

  double lo[3] = {INFINITY, INFINITY, INFINITY};
  for (int i = 0; i < n; ++i) {
    lo[0] = std::min(lo[0], g.x[i]);
    lo[1] = std::min(lo[1], g.y[i]);
    lo[2] = std::min(lo[2], g.z[i]);
  }
  // the order: the grid's columns left of the cut in x but the last, then the two columns on
  // either side of the cut, then the rest; Morton order within each of the four. The cut: between the 1000th and
  // the 1001st grain in x (a grain outweighs its scans: the median grain), on a column
  // boundary.
  std::vector<double> xs(g.x.begin(), g.x.begin() + n);
  std::sort(xs.begin(), xs.end());
  const double cell = kDiameter + skin, x_cut = 0.5 * (xs[n / 2 - 1] + xs[n / 2]);
  const auto mid = static_cast<std::uint32_t>(std::ceil((x_cut - lo[0]) / cell));
  lo[0] = x_cut - mid * cell;
  EXPECT_EQ(list.left_half(), static_cast<std::size_t>(n / 2));
  const auto cell_x = [&](std::uint32_t i) { return static_cast<std::uint32_t>((g.x[i] - lo[0]) / cell); };
  const auto group_of = [&](std::uint32_t i) {
    const std::uint32_t ix = cell_x(i);
    return ix + 1 < mid ? 0 : ix + 1 == mid ? 1 : ix == mid ? 2 : 3;
  };
  const auto code_of = [&](std::uint32_t i) {
    return morton_code(cell_x(i), static_cast<std::uint32_t>((g.y[i] - lo[1]) / cell),
                       static_cast<std::uint32_t>((g.z[i] - lo[2]) / cell));
  };
  std::size_t left = 0;
  for (int s = 0; s < n; ++s) left += group_of(perm[s]) <= 1;
  EXPECT_EQ(list.left_half(), left);
  for (int s = 1; s < n; ++s) {
    const int a = group_of(perm[s - 1]), b = group_of(perm[s]);
    ASSERT_LE(a, b) << "slot " << s;
    if (a == b) {
      ASSERT_LE(code_of(perm[s - 1]), code_of(perm[s])) << "slot " << s;
    }
  }

  GrainState p = g;
  p.permute(perm);
  for (int s = 0; s < n; ++s) {
    const std::uint32_t old = perm[s];
    ASSERT_EQ(p.id[s], g.id[old]);
    ASSERT_EQ(p.slot_of_id[p.id[s]], static_cast<std::uint32_t>(s));
    ASSERT_EQ(p.x[s], g.x[old]);
    ASSERT_EQ(p.vx[s], g.vx[old]);
    ASSERT_EQ(p.wz[s], g.wz[old]);
    ASSERT_EQ(p.mass_kg[s], g.mass_kg[old]);
    ASSERT_EQ(p.inv_inertia[s], g.inv_inertia[old]);
    ASSERT_EQ(p.material[s], g.material[old]);
  }
}

// A bed crowded on one side: the cut between the partitions follows the work (a grain
// weighing 20 scanned neighbours plus its own), not the grid's middle. The scan counts are
// checked first: each pair of grains in neighbouring cells is scanned once, from one of the
// two.
TEST(MortonCode, HalvesCarryEqualWork) {
  const double skin = 0.5e-3, cell = kDiameter + skin, grain_work = 20;
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(0, 1);
  GrainState g;
  for (int k = 0; k < 2000; ++k) {
    const double x = k < 1500 ? 0.012 * u(rng) : 0.012 + 0.028 * u(rng);
    g.add(x, 0.02 * u(rng), 0.02 * u(rng), kR, grain_mass(), 0);
  }
  NeighborList list;
  list.bin(g, skin);
  {
    double lo[3] = {INFINITY, INFINITY, INFINITY};
    for (std::size_t i = 0; i < g.size(); ++i) {
      lo[0] = std::min(lo[0], g.x[i]);
      lo[1] = std::min(lo[1], g.y[i]);
      lo[2] = std::min(lo[2], g.z[i]);
    }
    const auto cell_of = [&](std::size_t i, int d) {
      const double c[3] = {g.x[i], g.y[i], g.z[i]};
      return static_cast<int>((c[d] - lo[d]) / cell);
    };
    double neighbouring = 0;
    for (std::size_t i = 0; i < g.size(); ++i)
      for (std::size_t j = i + 1; j < g.size(); ++j) {
        bool near = true;
        for (int d = 0; d < 3; ++d) near = near && std::abs(cell_of(i, d) - cell_of(j, d)) <= 1;
        neighbouring += near;
      }
    const std::vector<double> scans = list.scans_per_grain();
    EXPECT_EQ(std::accumulate(scans.begin(), scans.end(), 0.0), neighbouring);
  }

  const auto perm = list.morton_permutation(g, skin, grain_work);
  const std::size_t left = list.left_half();
  ASSERT_GT(left, 0u);
  ASSERT_LT(left, g.size());
  double left_x_max = -INFINITY, right_x_min = INFINITY;
  for (std::size_t s = 0; s < g.size(); ++s)
    (s < left ? left_x_max : right_x_min) = s < left ? std::max(left_x_max, g.x[perm[s]]) : std::min(right_x_min, g.x[perm[s]]);
  EXPECT_LT(left_x_max, right_x_min);  // a plane between the halves
  // the halves' work, counted on the grid the sort used (shifted so that a column boundary
  // lies on the cut): the cut is the median of the work counted on the plain grid, so the
  // two differ by the grains whose counts the shift changed. The grid's middle (x = 20 mm)
  // would give the left ~80 % of the work, a cut between whole columns of the plain grid
  // up to 4 %.
  const std::vector<double> scans = list.scans_per_grain();
  double left_work = 0, total = 0;
  for (std::size_t s = 0; s < g.size(); ++s) {
    total += grain_work + scans[perm[s]];
    if (s < left) left_work += grain_work + scans[perm[s]];
  }
  EXPECT_NEAR(left_work / total, 0.5, 0.01);
}

}  // namespace
}  // namespace vd::testing
