// The resolved collision scheme (kernel/hertz_mindlin.hpp) against the converged impact,
// over the phase at which contact begins within a step (scenarios/phase_impacts.hpp).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <random>
#include <vector>

#include "scenarios/phase_impacts.hpp"

namespace vd::testing {
using namespace vd::scenarios;
namespace {

const double kSpeeds[] = {0.05, 0.1, 0.5, 1.0};

PhaseErrors pair_errors(double v, double dt, Collision scheme) {
  const PhaseErrors r = restitution_errors(v, dt, scheme, false);
  EXPECT_TRUE(r.all_over) << "the impacts must be over, v=" << v;
  return r;
}
PhaseErrors wall_errors(double v, double dt, Collision scheme) {
  const PhaseErrors r = restitution_errors(v, dt, scheme, true);
  EXPECT_TRUE(r.all_over) << "the impacts must be over, v=" << v;
  return r;
}

// Verlet's grain-grain error has almost no mean over the phases (its energy error is that
// of the shadow energy, odd in the onset phase) but each impact is off by up to ~1.3x its
// physical loss 1 - e. The resolved force steps the pair's own motion as its sub-steps of
// dt/4 do: what is left is Verlet's error at dt/4, 1/16 of it. Required: at dt, every
// impact within a tenth of its physical loss (nine tenths of the gap closed); at 2 dt, four
// times closer than Verlet at 2 dt (there the main steps' own error, at 6-10 steps per
// contact, is no longer small: comparable with Verlet's at dt above 0.5 m/s).
TEST(ResolvedCollision, GrainPairRestitutionOverOnsetPhases) {
  for (double v : kSpeeds) {
    const double loss = 1 - reference_head_on(v, kDiameter / 4, grain_mass() / 2, 153e6, 3e4).restitution;
    const auto verlet = pair_errors(v, kDt, Collision::verlet);
    const auto resolved = pair_errors(v, kDt, Collision::resolved);
    const auto resolved2 = pair_errors(v, 2 * kDt, Collision::resolved);
    const auto verlet2 = pair_errors(v, 2 * kDt, Collision::verlet);
    std::printf("pair v=%.2f loss %.3e | verlet dt: mean %+.2e max %.2e | resolved dt: mean %+.2e max %.2e | verlet 2dt: max %.2e | resolved 2dt: mean %+.2e max %.2e\n",
                v, loss, verlet.mean, verlet.max_abs, resolved.mean, resolved.max_abs, verlet2.max_abs, resolved2.mean, resolved2.max_abs);
    EXPECT_GT(verlet.max_abs, 0.5 * loss) << "the case must be one Verlet gets wrong, v=" << v;
    EXPECT_LT(resolved.max_abs, 0.1 * loss) << "v=" << v;
    EXPECT_LT(resolved2.max_abs, verlet2.max_abs / 4) << "v=" << v;
    // and it converges at second order: a quarter of the step, a sixteenth of the error
    // (a factor 4 allowed for the phase sampling)
    const auto fine = pair_errors(v, kDt / 4, Collision::resolved);
    EXPECT_LT(fine.max_abs, resolved.max_abs / 4) << "v=" << v;
    // and no bias even at 3 dt (5-7 steps per contact), which needs the pair's own applied
    // force out of the accelerations the next step holds for the other forces (with the
    // Hertz force at the last sample taken out instead, the mean was +0.7 of the loss at
    // 0.1 m/s)
    const auto resolved3 = pair_errors(v, 3 * kDt, Collision::resolved);
    std::printf("pair v=%.2f resolved 3dt: mean %+.2e max %.2e\n", v, resolved3.mean, resolved3.max_abs);
    EXPECT_LT(std::abs(resolved3.mean), 0.1 * loss) << "v=" << v;
  }
}

// The contact time, which the plain mean force over a step got 4.4e-4 short at dt (its
// positions lag the exact motion's by Verlet's midpoint error): with the triangle-weighted
// force the samples follow the pair's motion as its sub-steps integrate it, so the contact
// time is that of Verlet at dt / kResolvedSubsteps (1/16 of Verlet's error at dt). Required
// over the onset phases: within 1.5x Verlet's at the sub-step (the main step's own
// contribution, measured 1.06-1.12x at dt and 1.2-1.33x at 2 dt), and at most 1/8 of
// Verlet's at dt (the plain mean force was at 0.42).
TEST(ResolvedCollision, ContactTimeIsThatOfItsSubsteps) {
  const auto worst_error = [](double v, double dt, Collision scheme) {
    const double tc = reference_head_on(v, kDiameter / 4, grain_mass() / 2, 153e6, 3e4).contact_time_s;
    double worst = 0;
    for (int k = 0; k < kOnsetPhases; ++k) {
      Engine e = pair_at_phase(v, dt, scheme, (k + 0.5) / kOnsetPhases);
      const auto r = run_impact(e, [&] { return pair_overlap(e); }, static_cast<int>(0.01 / dt));
      worst = std::max(worst, std::abs(r.contact_time_s / tc - 1));
    }
    return worst;
  };
  for (double v : {0.1, 0.5, 1.0})
    for (double dt : {kDt, 2 * kDt}) {
      const double resolved = worst_error(v, dt, Collision::resolved);
      const double verlet = worst_error(v, dt, Collision::verlet);
      const double verlet_substep = worst_error(v, dt / kResolvedSubsteps, Collision::verlet);
      std::printf("contact time v=%.1f dt=%.3g: resolved %.2e, verlet %.2e, verlet at dt/%d %.2e\n", v, dt, resolved,
                  verlet, kResolvedSubsteps, verlet_substep);
      EXPECT_LT(resolved, 1.5 * verlet_substep) << "v=" << v << " dt=" << dt;
      EXPECT_LT(resolved, verlet / 8) << "v=" << v << " dt=" << dt;
    }
}

// A grain-wall impact is strongly damped (e ~ 0.3-0.4): Verlet's error there is the damping
// force's half-step lag, a bias of (1 - e) dt / (2 t_c) at most. The resolved force takes
// the overlap rate at the sample time, so only the O(dt^2) of that estimate is left:
// required, a bias at least four times smaller than Verlet's at dt and at 2 dt.
TEST(ResolvedCollision, WallRestitutionBiasShrinks) {
  for (double v : {0.1, 0.5}) {
    for (double dt : {kDt, 2 * kDt}) {
      const auto verlet = wall_errors(v, dt, Collision::verlet);
      const auto resolved = wall_errors(v, dt, Collision::resolved);
      std::printf("wall v=%.2f dt=%.3g | verlet mean %+.2e max %.2e | resolved mean %+.2e max %.2e\n", v, dt,
                  verlet.mean, verlet.max_abs, resolved.mean, resolved.max_abs);
      EXPECT_LT(resolved.max_abs, verlet.max_abs / 4) << "v=" << v << " dt=" << dt;
    }
  }
}

// The Coulomb cap takes the resolved normal force, so while the grain overlaps the floor a
// sliding impact transfers mu times the normal impulse tangentially. In the one or two
// steps before and after, where the sample is apart but the step's interval holds some of
// the contact, the normal force acts without friction (no history is born out of
// contact): at most 2 dt k_n sqrt(R) (v dt)^(3/2) of the 2 m v normal impulse, 2e-3 of it
// here. The spin follows exactly from the angular momentum about the contact point.
TEST(ResolvedCollision, SlidingImpactKeepsTheCoulombImpulseRatio) {
  const double vn = 0.1, mu = 0.5, R = kDiameter / 2;
  for (double phase : {0.1, 0.6}) {
    GrainState g;
    g.add(0, 0, R + 1e-4 + phase * vn * kDt, R, grain_mass(), 0);
    g.vx[0] = 6 * mu * 2 * vn;  // psi = 6: slides throughout
    g.vz[0] = -vn;
    EngineSettings s = free_space(kDt);
    s.collision = Collision::resolved;
    ContactCoefficients c = grain_wall();
    c.gamma_n = 0;
    Engine e(std::move(g), CoefficientTable(1), s);
    e.add_boundary(std::make_shared<Walls>(std::vector<WallShape>{PlaneWall{}}, Vibration{},
                                           std::vector<ContactCoefficients>{c}));
    e.run(static_cast<int>(0.002 / kDt));
    const auto& out = e.grains();
    ASSERT_GT(out.z[0], R + vn * kDt);  // left the floor
    const double dvt = out.vx[0] - 6 * mu * 2 * vn, dvn = out.vz[0] + vn;
    const double apart_share = 2 * kDt * c.kn_pa * std::sqrt(R) * std::pow(vn * kDt, 1.5) / (2 * grain_mass() * vn);
    EXPECT_LE(-dvt / (mu * dvn), 1.0 + 1e-9) << "phase " << phase;
    EXPECT_GE(-dvt / (mu * dvn), 1.0 - apart_share) << "phase " << phase;
    EXPECT_NEAR(out.wy[0] * 2 * R / (5 * -dvt), 1.0, 1e-9);
    EXPECT_NEAR(dvn / vn, 2.0, 1e-3);  // elastic normal impact, e_n ~ 1
  }
}

// A resting contact is where neglecting the other forces would show: the contact force
// alone would move the pair apart within the step and lower the mean force, and make the
// damping see a rate of -g dt/2 (a static overlap 0.6 % deeper than Hertz's on the damped
// floor, measured before the other forces were kept). With the others' part of the overlap
// acceleration held over the step, the pair at rest stays at rest: Hertz's static overlap
// (m g / (k_n sqrt(R)))^(2/3), to 1e-6 as Verlet's fixed point (test_two_body).
TEST(ResolvedCollision, RestingGrainHasHertzOverlap) {
  GrainState g;
  g.add(0, 0, kDiameter / 2, kDiameter / 2, grain_mass(), 0);
  EngineSettings s = free_space(kDt);
  s.gravity_m_s2 = {0, 0, -9.81};
  s.collision = Collision::resolved;
  Engine e(std::move(g), CoefficientTable(1), s);
  e.add_boundary(std::make_shared<Walls>(std::vector<WallShape>{PlaneWall{}}, Vibration{},
                                         std::vector<ContactCoefficients>{grain_wall()}));
  e.run(static_cast<int>(0.1 / kDt));
  const double R = kDiameter / 2;
  const double hertz = std::pow(grain_mass() * 9.81 / (61.1e6 * std::sqrt(R)), 2.0 / 3.0);
  const double measured = (R - e.grains().z[0]) / hertz - 1;
  std::printf("resting grain: overlap %+.3e relative to Hertz\n", measured);
  EXPECT_NEAR(measured, 0.0, 1e-6);
  EXPECT_LT(std::abs(e.grains().vz[0]), 1e-9);
}

// A grain resting on the floor and set rocking: its contact point oscillates on the
// tangential spring, g_x = v0 cos(w t), w^2 = k_t sqrt(R xi) / m_t with the reduced mass
// m_t = m / (1 + m R^2 / I) = 2/7 m of a solid sphere (rolling, the other mode, carries no
// g_x). Verlet's discrete oscillation runs fast, at (2 / dt) asin(w dt / 2); the resolved
// scheme steps the spring with the stiffness at which Verlet's frequency is w (hertz_mindlin.hpp),
// so its period is the true one. The period is measured from the zero crossings of g_x over
// ten periods, located by linear interpolation (where g_x is nearly linear: its error is
// third order in w dt, 1e-4 of the period at 3 dt). Required: Verlet on its own discrete
// period and the resolved scheme on the true one, to 2e-5 at dt and 2e-4 at 3 dt, while
// Verlet's is off by (w dt)^2 / 24 = 5.7e-4 and 5.1e-3. Tangential damping is off.
double rocking_period(double dt, Collision scheme) {
  GrainState g;
  const double R = kDiameter / 2, m = grain_mass();
  const ContactCoefficients c{61.1e6, 132e6, 3e7, 0.0, 0.5};
  const double xi0 = std::pow(m * 9.81 / (c.kn_pa * std::sqrt(R)), 2.0 / 3.0);
  g.add(0, 0, R - xi0, R, m, 0);
  g.vx[0] = 2e-4;  // the tangential force peaks at m_t w v0, a sixth of mu m g
  EngineSettings s = free_space(dt);
  s.gravity_m_s2 = {0, 0, -9.81};
  s.collision = scheme;
  Engine e(std::move(g), CoefficientTable(1), s);
  e.add_boundary(std::make_shared<Walls>(std::vector<WallShape>{PlaneWall{}}, Vibration{},
                                         std::vector<ContactCoefficients>{c}));
  const auto gx = [&] { return e.grains().vx[0] - R * e.grains().wy[0]; };
  std::vector<double> crossings;
  double prev = gx();
  while (crossings.size() < 21) {
    const double t0 = e.time_s();
    e.step();
    const double cur = gx();
    if ((prev > 0) != (cur > 0)) crossings.push_back(t0 + dt * prev / (prev - cur));
    prev = cur;
  }
  return (crossings.back() - crossings.front()) / 10;
}

TEST(ResolvedCollision, RockingGrainKeepsTheTangentialSpringsPeriod) {
  const double R = kDiameter / 2, m = grain_mass();
  const double xi0 = std::pow(m * 9.81 / (61.1e6 * std::sqrt(R)), 2.0 / 3.0);
  const double w = std::sqrt(132e6 * std::sqrt(R * xi0) / (2.0 / 7.0 * m));
  for (const double f : {1.0, 3.0}) {
    const double dt = f * kDt, tol = f == 1.0 ? 2e-5 : 2e-4;
    const double verlet = rocking_period(dt, Collision::verlet), resolved = rocking_period(dt, Collision::resolved);
    const double verlet_discrete = 2 * M_PI / (2 / dt * std::asin(w * dt / 2));
    std::printf("rocking at %.0f dt: Verlet %+.2e against its discrete period, resolved %+.2e against the true one\n", f,
                verlet / verlet_discrete - 1, resolved * w / (2 * M_PI) - 1);
    EXPECT_NEAR(verlet / verlet_discrete, 1.0, tol);
    EXPECT_NEAR(resolved * w / (2 * M_PI), 1.0, tol);
  }
}

// An oblique grain-grain impact that sticks throughout (mu = 100) with damping off loses
// exactly the energy left in the tangential spring when the contact ends, so it measures
// how well a scheme follows the spring's oscillation over the contact (~2.3 half periods of
// it per impact). Verlet runs fast in phase and integrates the first step's shear over the
// whole step, wherever in it the contact began. The resolved scheme corrects both (the
// stiffness at which Verlet's frequency is the spring's, the shear from the onset between
// the two samples); what is left comes from the spring's stiffness changing with the
// overlap. Required at 3 dt, at 20 and 45 degrees: a bias within 1/5 of Verlet's at dt and
// a largest error within 1/3 (measured 1/10 and 1/4; with the first step's shear over the
// whole step the bias was 3.4-3.7x Verlet's).
TEST(ResolvedCollision, StuckObliqueImpactKeepsTheSpringsEnergy) {
  ContactCoefficients c = grain_grain();
  c.mu = 100;
  c.gamma_n = c.gamma_t = 0;
  for (const double deg : {20.0, 45.0}) {
    const double a = deg * M_PI / 180;
    const PhaseErrors verlet = oblique_loss_errors(0.1, a, kDt, Collision::verlet, false, c);
    const PhaseErrors resolved = oblique_loss_errors(0.1, a, 3 * kDt, Collision::resolved, false, c);
    std::printf("stuck oblique impact at %.0f deg: loss error Verlet dt %+.2e (largest %.1e), resolved 3 dt %+.2e (%.1e)\n", deg,
                verlet.mean, verlet.max_abs, resolved.mean, resolved.max_abs);
    EXPECT_LT(std::abs(resolved.mean), 0.2 * std::abs(verlet.mean)) << deg << " deg";
    EXPECT_LT(resolved.max_abs, verlet.max_abs / 3) << deg << " deg";
  }
}

// The loss of oblique impacts over the impact parameters of a gas (b^2 uniform, 8 angles,
// 16 onset phases each; scenarios/phase_impacts.hpp), at 0.1 m/s with the scene's coefficients:
// the energy a bed's impacts dissipate too much. On the wall, whose strong normal damping
// makes most of the loss, the resolved force's exact normal motion leaves at 3 dt a tenth
// of Verlet's error at dt (measured 1.6e-4 against 1.6e-3); grain-grain, where friction
// makes it, the resolved scheme at dt is within Verlet's (6.0e-4 against 1.1e-3) but at 3 dt
// three times it (3.4e-3: the Coulomb cap's stick-slip transitions at ~3 steps a half period
// of the tangential spring; yet random binary impacts with a bed's spins lose at 3 dt only
// 7e-4 too much: what cools the deep bed at 3 dt is the impacts of grains also in a
// dissipative contact, bench/results/speed_error_*.md). Required: the wall's aggregate at
// 3 dt within 1/4 of Verlet's at dt, grain-grain's at dt within Verlet's.
TEST(ResolvedCollision, ObliqueLossOverImpactParameters) {
  const PhaseErrors wall_verlet = oblique_loss_over_impact_parameters(0.1, kDt, Collision::verlet, true);
  const PhaseErrors wall_resolved = oblique_loss_over_impact_parameters(0.1, 3 * kDt, Collision::resolved, true);
  const PhaseErrors pair_verlet = oblique_loss_over_impact_parameters(0.1, kDt, Collision::verlet, false);
  const PhaseErrors pair_resolved = oblique_loss_over_impact_parameters(0.1, kDt, Collision::resolved, false);
  std::printf("oblique loss over b^2: wall Verlet dt %+.2e, resolved 3 dt %+.2e; grain-grain Verlet dt %+.2e, resolved dt %+.2e\n",
              wall_verlet.mean, wall_resolved.mean, pair_verlet.mean, pair_resolved.mean);
  EXPECT_LT(std::abs(wall_resolved.mean), 0.25 * std::abs(wall_verlet.mean));
  EXPECT_LT(std::abs(pair_resolved.mean), std::abs(pair_verlet.mean));
}

// A grain falling at 0.1 m/s onto one resting on the floor (scenarios/phase_impacts.hpp): each
// of the two contacts' force is the other's "other force", which the resolved flows held at
// its last evaluation over the step; in a chain that lags by a step, and the energy out was
// 12x further from the converged one than Verlet's at dt (2.5e-3 against 2.1e-4, too
// little), 4x that at 2 dt. Extrapolated from the last two evaluations it is second order.
// Required: the bias and the largest error at dt within 2x Verlet's.
TEST(ResolvedCollision, ThreeBodyChainFollowsTheOtherContact) {
  const PhaseErrors verlet = chain_errors(0.1, kDt, Collision::verlet);
  const PhaseErrors resolved = chain_errors(0.1, kDt, Collision::resolved);
  const PhaseErrors resolved2 = chain_errors(0.1, 2 * kDt, Collision::resolved);
  std::printf("three-body chain: energy out error Verlet dt %+.2e (largest %.1e), resolved dt %+.2e (%.1e), 2 dt %+.2e (%.1e)\n",
              verlet.mean, verlet.max_abs, resolved.mean, resolved.max_abs, resolved2.mean, resolved2.max_abs);
  EXPECT_LT(std::abs(resolved.mean), 2 * std::abs(verlet.mean));
  EXPECT_LT(resolved.max_abs, 2 * verlet.max_abs);
}

// Newton's cradle, frictionless and undamped (scenarios/phase_impacts.hpp): energy in equals
// energy out. Verlet conserves a shadow energy, so over the onset phases its error has no
// mean (measured 6e-7 at dt, with single phases up to 3.6e-4). The resolved flows hold the
// other contact's force over [t - dt, t + dt], extrapolated from its last two evaluations:
// the middle grain's two contacts then lose energy to each other, -1.2e-5 at dt, growing as
// ~dt^5 (-3.7e-4 at 2 dt, -2.5e-3 at 3 dt; the deep bed's loss at 3 dt is another one, which
// needs a dissipative partner as well, bench/results/speed_error_*.md). Held without the
// extrapolation it was -1.2e-4 at dt. Required at dt: Verlet's mean within 2e-5, and every
// phase of the resolved scheme's within 5e-5.
TEST(ResolvedCollision, NewtonsCradleKeepsItsEnergy) {
  const PhaseErrors verlet = cradle_energy_errors(0.1, kDt, Collision::verlet);
  const PhaseErrors resolved = cradle_energy_errors(0.1, kDt, Collision::resolved);
  const PhaseErrors resolved2 = cradle_energy_errors(0.1, 2 * kDt, Collision::resolved);
  const PhaseErrors resolved3 = cradle_energy_errors(0.1, 3 * kDt, Collision::resolved);
  std::printf("Newton's cradle: energy out error Verlet dt %+.2e (largest %.1e), resolved dt %+.2e (%.1e), 2 dt %+.2e, 3 dt %+.2e\n",
              verlet.mean, verlet.max_abs, resolved.mean, resolved.max_abs, resolved2.mean, resolved3.mean);
  EXPECT_TRUE(verlet.all_over && resolved.all_over) << "the grains must be apart again";
  EXPECT_LT(std::abs(verlet.mean), 2e-5);
  EXPECT_LT(resolved.max_abs, 5e-5);
}

// The floor, the bed's only source of energy, moves: z = A sin(2 pi nu t) at Gamma 39.8. In
// the floor's frame an impact is one on a static floor with the floor's acceleration as a
// body force, which the resolved flows hold over the step like any other force, so the
// floor's motion should add no error of its own to the energy a grain leaves with. Required:
// the bias (mean over the floor's phases) and the largest error within 1.5x the static
// floor's, at dt and 2 dt. With the walls' velocity at t instead of t - dt/2 (the grains'
// last drift), the rate did not match the last step's overlap: a bias up to 3x and a
// largest error 2.5-7x the static floor's, growing linearly in dt.
TEST(ResolvedCollision, VibratingFloorAddsNoErrorOfItsOwn) {
  for (const double v : {0.3, 1.0}) {
    const std::vector<double> ref_moving = floor_bounce_references(v, kPaperFloor);
    const std::vector<double> ref_still = floor_bounce_references(v, Vibration{});
    for (const double f : {1.0, 2.0}) {
      const PhaseErrors moving = floor_bounce_errors(v, f * kDt, Collision::resolved, kPaperFloor, ref_moving);
      const PhaseErrors still = floor_bounce_errors(v, f * kDt, Collision::resolved, Vibration{}, ref_still);
      std::printf("floor bounce v=%.1f at %.0f dt: KE out bias %+.2e vibrating, %+.2e static (largest %.1e, %.1e)\n", v, f,
                  moving.mean, still.mean, moving.max_abs, still.max_abs);
      EXPECT_LT(std::abs(moving.mean), 1.5 * std::abs(still.mean)) << "v=" << v << " dt factor " << f;
      EXPECT_LT(moving.max_abs, 1.5 * still.max_abs) << "v=" << v << " dt factor " << f;
    }
  }
}


// The candidate test's form of takes_part (no square root) against the gap itself, over
// random pairs within twice the reach: both agree but where the gap is within its
// estimate's excess, gap^2 / (2 r), of the distance the pair closes in the step.
TEST(ResolvedCollision, PairTestWithoutSquareRootIsTheGapTest) {
  ContactStep step;
  step.dt_s = 3 * kDt;
  step.scheme = Collision::resolved;
  step.reach_m = 5e-5;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> gap(-1e-5, 2 * step.reach_m), speed(0, 2.0);
  int differ = 0, closing = 0;
  for (int n = 0; n < 100000; ++n) {
    const double r_sum = kDiameter, d = r_sum + gap(rng), s = speed(rng);
    const bool exact = step.takes_part(d - r_sum, [&] { return s * s; });
    const bool squared = step.pair_takes_part(d * d, r_sum, s * s);
    closing += exact && d > r_sum;
    if (exact == squared) continue;
    ++differ;
    const double g = d - r_sum;
    EXPECT_LT(std::abs(g - s * step.dt_s), 1.01 * g * g / (2 * r_sum)) << "gap " << g << " speed " << s;
  }
  std::printf("pair test: %d of 100000 differ from the gap test (%d apart and closing)\n", differ, closing);
  EXPECT_GT(closing, 10000);  // the sample covers the pairs that take part apart
  EXPECT_LT(differ, 500);
}

}  // namespace
}  // namespace vd::testing
