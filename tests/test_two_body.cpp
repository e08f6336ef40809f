// Two-body impacts against contact mechanics: Hertz theory, a converged integration of the
// same force law, LAMMPS on the same case, and the Coulomb limit for oblique impacts.
#include <gtest/gtest.h>

#include <cstdio>

#include "scenarios/impact_measurement.hpp"
#include "scenarios/small_scenes.hpp"

namespace vd::testing {
using namespace vd::scenarios;
namespace {

const double kSpeeds[] = {0.05, 0.1, 0.5, 1.0};

double wall_overlap(const Engine& e) { return e.grains().radius_m[0] - e.grains().z[0]; }
int max_steps(double dt) { return static_cast<int>(0.01 / dt); }

// relative speed after / before, along the line of centres
double pair_restitution(const Engine& e, double v) {
  const auto& g = e.grains();
  const std::size_t a = g.slot_of_id[0], b = g.slot_of_id[1];
  return -(g.vx[a] - g.vx[b]) / v;
}

TEST(ReferenceImpact, MatchesHertzTheoryWithoutDamping) {
  for (double v : kSpeeds) {
    const double m = grain_mass() / 2, r = kDiameter / 4, kn = 153e6;
    const auto ref = reference_head_on(v, r, m, kn, 0.0);
    EXPECT_NEAR(ref.restitution, 1.0, 1e-9);
    EXPECT_NEAR(ref.contact_time_s / hertz_contact_time(v, r, m, kn), 1.0, 1e-6);
    EXPECT_NEAR(ref.max_overlap_m / hertz_max_overlap(v, r, m, kn), 1.0, 1e-6);
  }
}

// Velocity Verlet is second order: on an oscillator of frequency w its phase error per
// half period is (w dt)^2 / 24 (relative), with w = pi / t_c here, and its energy departs
// from the conserved shadow energy by at most (w dt)^2 / 4, i.e. |e - 1| <= (w dt)^2 / 8.
// The Hertz force is not smooth at onset, so t_c and xi_max get 0.25 (w dt)^2, six times the
// harmonic phase figure. A first-order defect (a missing half kick, a lagged force) would
// miss these by an order of magnitude: dt / t_c is 20x larger than (dt / t_c)^2 here.
TEST(HeadOnImpact, ContactTimeAndMaxOverlapMatchHertzWithDampingOff) {
  for (double dt : {kDt, kDt / 4}) {
    for (double v : kSpeeds) {
      ContactCoefficients gg = grain_grain(), gw = grain_wall();
      gg.gamma_n = gg.gamma_t = gw.gamma_n = gw.gamma_t = 0;
      Engine pair = two_grains(v, dt, gg);
      const auto rp = run_impact(pair, [&] { return pair_overlap(pair); }, max_steps(dt));
      const double m = grain_mass() / 2, r = kDiameter / 4;
      const double tc = hertz_contact_time(v, r, m, gg.kn_pa);
      const double tol = 0.25 * std::pow(M_PI * dt / tc, 2);
      EXPECT_NEAR(rp.contact_time_s / tc, 1.0, tol) << "pair v=" << v << " dt=" << dt;
      EXPECT_NEAR(rp.max_overlap_m / hertz_max_overlap(v, r, m, gg.kn_pa), 1.0, tol);
      EXPECT_NEAR(pair_restitution(pair, v), 1.0, tol / 2);

      Engine wall = grain_on_plane(v, 0.0, dt, gw);
      const auto rw = run_impact(wall, [&] { return wall_overlap(wall); }, max_steps(dt));
      const double tcw = hertz_contact_time(v, kDiameter / 2, grain_mass(), gw.kn_pa);
      const double tolw = 0.25 * std::pow(M_PI * dt / tcw, 2);
      EXPECT_NEAR(rw.contact_time_s / tcw, 1.0, tolw) << "wall v=" << v << " dt=" << dt;
      EXPECT_NEAR(rw.max_overlap_m / hertz_max_overlap(v, kDiameter / 2, grain_mass(), gw.kn_pa), 1.0, tolw);
      EXPECT_NEAR(wall.grains().vz[0] / v, 1.0, tolw / 2);
      std::printf("elastic v=%.2f dt=%.3g: pair t_c err %+.2e xi err %+.2e e err %+.2e (tol %.1e) | wall t_c err %+.2e e err %+.2e (tol %.1e)\n",
                  v, dt, rp.contact_time_s / tc - 1, rp.max_overlap_m / hertz_max_overlap(v, r, m, gg.kn_pa) - 1, pair_restitution(pair, v)-1, tol,
                  rw.contact_time_s / tcw - 1, wall.grains().vz[0] / v - 1, tolw);
    }
  }
}

// The damped restitution against the converged integration of the same law. Two errors add:
// the elastic one above, (pi dt / t_c)^2 / 8, and the damping force's lag: as in LAMMPS, it
// is evaluated with the half-step velocity v^{n+1/2}, half a step late, so the dissipated
// work is first order, off by at most (dt / 2) / t_c of itself: (1 - e) dt / (2 t_c).
double restitution_tolerance(double dt, double tc, double e_ref) {
  return std::pow(M_PI * dt / tc, 2) / 8 + (1 - e_ref) * dt / (2 * tc);
}

TEST(HeadOnImpact, RestitutionAgainstConvergedReference) {
  for (double v : kSpeeds) {
    const auto ref = reference_head_on(v, kDiameter / 4, grain_mass() / 2, 153e6, 3e4);
    const auto refw = reference_head_on(v, kDiameter / 2, grain_mass(), 61.1e6, 3e7);
    for (double dt : {kDt, kDt / 4, kDt / 16, kDt / 64}) {
      Engine pair = two_grains(v, dt, grain_grain());
      const auto rp = run_impact(pair, [&] { return pair_overlap(pair); }, max_steps(dt));
      const double e = pair_restitution(pair, v);
      EXPECT_NEAR(e, ref.restitution, restitution_tolerance(dt, ref.contact_time_s, ref.restitution))
          << "pair v=" << v << " dt=" << dt;
      Engine wall = grain_on_plane(v, 0.0, dt, grain_wall());
      run_impact(wall, [&] { return wall_overlap(wall); }, max_steps(dt));
      const double ew = wall.grains().vz[0] / v;
      EXPECT_NEAR(ew, refw.restitution, restitution_tolerance(dt, refw.contact_time_s, refw.restitution))
          << "wall v=" << v << " dt=" << dt;
      std::printf("v=%.2f dt=%.3g steps=%d: pair 1-e %.4e (ref %.4e) err %+.2e | wall e %.5f (ref %.5f) err %+.2e\n",
                  v, dt, rp.steps_in_contact, 1 - e, 1 - ref.restitution, e - ref.restitution, ew,
                  refw.restitution, ew - refw.restitution);
    }
  }
}

// Same scheme as LAMMPS, same numbers: lammps/decks/in.twoparticle (theta 0, gap 0.1 mm) run
// with Debian's LAMMPS 29Sep2021 on 2026-12-13 printed these final speeds (15 digits), at dt
// and dt/10. Only the order of floating-point operations differs: agreement to 1e-10 in e.
TEST(HeadOnImpact, RestitutionMatchesLammpsOnTheSameCase) {
  struct Case { double v; int dt_divisor; double lammps_vx1; };
  const Case cases[] = {
      {0.05, 1, -0.0249884926607179}, {0.05, 10, -0.0249930049329406},
      {0.1, 1, -0.0499946431746234},  {0.1, 10, -0.0499839835778698},
      {0.5, 1, -0.249904096161835},   {0.5, 10, -0.249889396010718},
      {1.0, 1, -0.499760473123418},   {1.0, 10, -0.499744914192367}};
  for (const Case& c : cases) {
    const double dt = kDt / c.dt_divisor;
    Engine pair = two_grains(c.v, dt, grain_grain());
    pair.run(static_cast<int>(std::lround((1e-4 / c.v + 0.006) / dt)));
    const auto& g = pair.grains();
    EXPECT_NEAR(g.vx[g.slot_of_id[0]] / c.lammps_vx1, 1.0, 1e-10) << "v=" << c.v << " dt/" << c.dt_divisor;
  }
}

// lammps/decks/in.walldrop with wall=plane (fix wall/gran zplane): a grain dropped from rest
// 12.742 mm above the floor under gravity; LAMMPS's state at step 3809, just after rebound.
TEST(WallImpact, DropMatchesLammpsFlatWall) {
  GrainState g;
  g.add(0, 0, 0.002 + 0.012742, kDiameter / 2, grain_mass(), 0);
  EngineSettings s = free_space(kDt);
  s.gravity_m_s2 = {0, 0, -9.81};
  Engine e(std::move(g), CoefficientTable(1), s);
  e.add_boundary(std::make_shared<Walls>(std::vector<WallShape>{PlaneWall{}}, Vibration{},
                                         std::vector<ContactCoefficients>{grain_wall()}));
  e.run(3809);
  EXPECT_NEAR(e.grains().z[0] / 0.00200059534844387, 1.0, 1e-10);
  EXPECT_NEAR(e.grains().vz[0] / 0.13386323167438, 1.0, 1e-9);
}

// Oblique impacts on a flat wall (Chung & Ooi 2011, test 4; Maw, Barber & Fawcett 1976).
// psi = v_cp / (mu (1 + e_n) v_n) compares the contact point's tangential speed with what
// Coulomb friction can remove. For psi > 7/2 the contact slides throughout: the tangential
// impulse is exactly mu times the normal one, so Delta v_t = -mu Delta v_n, the spin is
// omega = 5 mu (1 + e_n) v_n / (2 R), and the contact point leaves with e_t = 1 - 7 / (2 psi).
// Whatever the regime, the wall's forces act at the contact point, so the angular momentum
// about it is conserved: I Delta omega = -m R n x Delta v. Both are exact for the
// discrete scheme (impulses are sums of the same forces), hence the 1e-9 tolerances.
// Normal damping is off so that |F_n| = F_n and the normal impulse is m (1 + e_n) v_n.
struct ObliqueResult { double dvt, dvn, omega_y, et; };
ObliqueResult oblique_on_wall(double vn, double vt, double dt) {
  ContactCoefficients c = grain_wall();
  c.gamma_n = 0;
  Engine e = grain_on_plane(vn, vt, dt, c);
  run_impact(e, [&] { return wall_overlap(e); }, max_steps(dt));
  const auto& g = e.grains();
  const double R = g.radius_m[0];
  // contact point velocity: v + omega x (-R n), n = +z
  const double vcp_after = g.vx[0] - R * g.wy[0];
  return {g.vx[0] - vt, g.vz[0] + vn, g.wy[0], vcp_after / vt};
}

TEST(ObliqueImpact, SlidingRegimeFollowsTheCoulombLimit) {
  const double vn = 0.1, mu = 0.5, R = kDiameter / 2;
  for (double psi : {4.0, 6.0, 10.0}) {
    // e_n is ~1 with gamma_n = 0; take the measured one for psi
    const double vt = psi * mu * 2 * vn;
    const auto r = oblique_on_wall(vn, vt, kDt);
    const double en = r.dvn / vn - 1;
    const double psi_true = vt / (mu * (1 + en) * vn);
    EXPECT_NEAR(-r.dvt / (mu * r.dvn), 1.0, 1e-9) << "psi=" << psi;
    EXPECT_NEAR(r.omega_y / (5 * mu * (1 + en) * vn / (2 * R)), 1.0, 1e-9);
    EXPECT_NEAR(r.et, 1 - 7 / (2 * psi_true), 1e-9);
  }
}

TEST(ObliqueImpact, StickingRegimeStaysInsideTheCoulombCone) {
  const double vn = 0.1, mu = 0.5, R = kDiameter / 2;
  for (double psi : {0.25, 0.5, 1.0, 2.0}) {
    const double vt = psi * mu * 2 * vn;
    const auto r = oblique_on_wall(vn, vt, kDt);
    // less tangential impulse than full sliding would give, and the angular momentum balance
    EXPECT_LT(-r.dvt, mu * r.dvn * (1 - 1e-3)) << "psi=" << psi;
    EXPECT_NEAR(r.omega_y / (5 * -r.dvt / (2 * R)), 1.0, 1e-9);
    // the tangential spring may reverse the contact point or leave it partly sliding,
    // but never with more speed than it came in with
    EXPECT_LT(std::abs(r.et), 1.0) << "psi=" << psi;
    // and the result is converged in dt: against dt / 16, within the first-order lag bound
    const auto fine = oblique_on_wall(vn, vt, kDt / 16);
    EXPECT_NEAR(r.et, fine.et, 0.05) << "psi=" << psi;
  }
}

// Two grains in a sliding oblique impact: linear momentum is conserved exactly. With the
// LAMMPS torque convention (-R_i n x F_t on each grain) angular momentum is conserved up to
// the lever arm of the overlap: dL/dt = -xi n x F_t, so |Delta L| / L <= xi_max / R.
TEST(ObliqueImpact, GrainPairMomentumAndAngularMomentum) {
  const double v = 1.0, theta = 60 * M_PI / 180, b = kDiameter * std::sin(theta);
  Engine e = two_grains(v, kDt, grain_grain(), b);
  e.run(max_steps(kDt) / 4);
  const auto& g = e.grains();
  const double m = g.mass_kg[0], I = 1 / g.inv_inertia[0];
  double px = 0, py = 0, Lz = 0;
  for (std::size_t i = 0; i < 2; ++i) {
    px += m * g.vx[i];
    py += m * g.vy[i];
    Lz += m * (g.x[i] * g.vy[i] - g.y[i] * g.vx[i]) + I * g.wz[i];
  }
  EXPECT_NEAR(px, 0.0, 1e-15 * m * v);
  EXPECT_NEAR(py, 0.0, 1e-15 * m * v);
  const double L0 = m * b * v / 2;  // each grain: (b/2)(v/2) m
  const double xi_max = hertz_max_overlap(v, kDiameter / 4, m / 2, 153e6);
  EXPECT_NEAR(Lz / L0, 1.0, xi_max / (kDiameter / 2));
  // the grains spin, in the same sense (friction rolls them against each other)
  EXPECT_GT(std::abs(g.wz[0]), 1.0);
  EXPECT_NEAR(g.wz[0], g.wz[1], 1e-9 * std::abs(g.wz[0]));
}

// A grain resting on the floor sinks to the static Hertz overlap (m g / (k_n sqrt(R)))^(2/3);
// Verlet's fixed point is the exact equilibrium, and the wall damping (0.4 restitution)
// leaves an oscillation far below the 1e-6 tolerance after 0.1 s.
TEST(StaticContact, RestingGrainHasHertzOverlap) {
  Engine e = grain_on_plane(0.0, 0.0, kDt, grain_wall(), 0.0, {0, 0, -9.81});
  e.run(static_cast<int>(0.1 / kDt));
  const double R = kDiameter / 2;
  const double expected = std::pow(grain_mass() * 9.81 / (61.1e6 * std::sqrt(R)), 2.0 / 3.0);
  EXPECT_NEAR((R - e.grains().z[0]) / expected, 1.0, 1e-6);
  EXPECT_LT(std::abs(e.grains().vz[0]), 1e-9);
}

}  // namespace
}  // namespace vd::testing
