// Hard cases at the steps the shipped scenes and sweeps use (Verlet at the paper's dt, the
// resolved scheme at dt and 3 dt): impacts up to 20 m/s, grain-grain and onto a wall,
// grazing wall impacts at 1-89 degrees, the smallest grain a scene allows against the
// largest. Each impact either ends within the error of a Verlet step of its size, or is
// stopped by the stability guard with its message. The numbers printed are the measurement
// behind docs/physics.md's table of the speeds at which an impact may leave faster than it came.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "scenarios/impact_measurement.hpp"
#include "scenarios/phase_impacts.hpp"

namespace vd::testing {
using namespace vd::scenarios;
namespace {

struct Step {
  Collision scheme;
  int k;  // the step is k dt
  const char* name;
};
const Step kSteps[] = {{Collision::verlet, 1, "verlet dt"}, {Collision::resolved, 1, "resolved dt"},
                       {Collision::resolved, 3, "resolved 3 dt"}};

// Velocity Verlet's bound on a contact of t_c / dt steps, elastic part and damping lag
// (tests/test_two_body.cpp): the error any scheme here must stay within at its step
double verlet_bound(double dt, double tc, double e_ref) {
  return std::pow(M_PI * dt / tc, 2) / 8 + (1 - e_ref) * dt / (2 * tc);
}

double kinetic_energy(const Engine& e) {
  const auto& g = e.grains();
  double k = 0;
  for (std::size_t i = 0; i < g.size(); ++i)
    k += 0.5 * g.mass_kg[i] * (g.vx[i] * g.vx[i] + g.vy[i] * g.vy[i] + g.vz[i] * g.vz[i]) +
         0.5 / g.inv_inertia[i] * (g.wx[i] * g.wx[i] + g.wy[i] * g.wy[i] + g.wz[i] * g.wz[i]);
  return k;
}

double restitution_out(const Engine& e, double v, bool wall) {
  const GrainState& g = e.grains();
  return wall ? g.vz[0] / v : -(g.vx[g.slot_of_id[0]] - g.vx[g.slot_of_id[1]]) / v;
}

// 5 and 10 m/s (impacts of 9-10 Verlet steps at dt, 3 at 3 dt): over every onset phase,
// within the bound; a wall impact (e = 0.07-0.12) never gains energy
TEST(HardCase, FastImpactsStayWithinTheStepsBound) {
  for (double v : {1.0, 2.0, 5.0, 10.0})
    for (const Step& st : kSteps)
      for (bool wall : {false, true}) {
        const double dt = st.k * kDt;
        const auto ref = wall ? reference_head_on(v, kDiameter / 2, grain_mass(), 61.1e6, 3e7)
                              : reference_head_on(v, kDiameter / 4, grain_mass() / 2, 153e6, 3e4);
        double e_max = -1, err_max = 0;
        for (int p = 0; p < kOnsetPhases; ++p) {
          const double phase = (p + 0.5) / kOnsetPhases;
          Engine e = wall ? wall_at_phase(v, dt, st.scheme, phase) : pair_at_phase(v, dt, st.scheme, phase);
          e.run(static_cast<int>(2e-4 / (v * dt)) + 4 * static_cast<int>(ref.contact_time_s / dt) + 8);
          const double eo = restitution_out(e, v, wall);
          e_max = std::max(e_max, eo);
          err_max = std::max(err_max, std::abs(eo - ref.restitution));
        }
        const double bound = verlet_bound(dt, ref.contact_time_s, ref.restitution);
        std::printf("%-13s %s v = %4.1f m/s: %4.1f steps per contact, e_ref %.5f, max e %.5f, max |e - e_ref| %.2e "
                    "(bound %.2e)%s\n", st.name, wall ? "wall" : "pair", v, ref.contact_time_s / dt, ref.restitution,
                    e_max, err_max, bound, e_max > 1 ? "  LEAVES FASTER" : "");
        EXPECT_LE(err_max, bound) << st.name << (wall ? " wall" : " pair") << " v=" << v;
        if (wall) {
          EXPECT_LT(e_max, 1.0) << st.name << " v=" << v;
        }
        // at 1 m/s (14 steps per contact under Verlet, 4.8 resolved at 3 dt) no pair gains
        // energy: the step counts above which `check` does not warn (tools/vibrodem.cpp)
        if (!wall && v == 1.0) {
          EXPECT_LT(e_max, 1.0) << st.name;
        }
      }
}

// 20 m/s: the overlap passes a third of a radius within a step or two; the guard stops the
// run with the pair (or the wall), the step and its advice, at every onset phase
TEST(HardCase, ImpactsAt20MetresPerSecondAreStoppedByTheGuard) {
  for (const Step& st : kSteps)
    for (bool wall : {false, true})
      for (int p = 0; p < kOnsetPhases; ++p) {
        const double phase = (p + 0.5) / kOnsetPhases, dt = st.k * kDt;
        Engine e = wall ? wall_at_phase(20.0, dt, st.scheme, phase) : pair_at_phase(20.0, dt, st.scheme, phase);
        try {
          e.run(static_cast<int>(2e-4 / (20.0 * dt)) + 50);
          ADD_FAILURE() << st.name << (wall ? " wall" : " pair") << " at 20 m/s ran through, e = "
                        << restitution_out(e, 20.0, wall);
        } catch (const StabilityError& err) {
          const std::string what = err.what();
          EXPECT_NE(what.find("overlap"), std::string::npos) << what;
          EXPECT_NE(what.find("time step"), std::string::npos) << what;
        }
      }
}

// Grazing impacts onto the floor at 1 and 5 m/s, 1-89 degrees from the plane: the floor takes
// energy (normal damping, tangential spring, Coulomb sliding) and never gives any
TEST(HardCase, GrazingWallImpactsGainNoEnergyAtAnyAngle) {
  for (double v : {1.0, 5.0})
    for (const Step& st : kSteps)
      for (double deg : {1.0, 3.0, 10.0, 20.0, 30.0, 45.0, 60.0, 75.0, 85.0, 89.0}) {
        const double a = deg * M_PI / 180, dt = st.k * kDt;
        double worst = 0;
        for (int p = 0; p < 4; ++p) {
          GrainState g;
          g.add(0, 0, kDiameter / 2 + 1e-4 + (p + 0.5) / 4 * v * std::sin(a) * dt, kDiameter / 2, grain_mass(), 0);
          g.vx[0] = v * std::cos(a);
          g.vz[0] = -v * std::sin(a);
          Engine e = grains_on_floor(std::move(g), dt, st.scheme);
          const double k0 = kinetic_energy(e);
          e.run(static_cast<int>((1e-4 + 2 * v * dt) / (v * std::sin(a) * dt)) + 400);
          EXPECT_GT(e.grains().vz[0], 0.0) << "the impact must be over: " << st.name << " " << deg << " deg";
          worst = std::max(worst, kinetic_energy(e) / k0);
        }
        if (deg == 1.0 || deg == 45.0 || deg == 89.0)
          std::printf("%-13s grazing v = %.0f m/s at %2.0f deg: kinetic energy after / before at most %.6f\n", st.name, v,
                      deg, worst);
        EXPECT_LT(worst, 1.0) << st.name << " v=" << v << " at " << deg << " deg";
      }
}

// The smallest grain a scene allows at the paper's step (dt = its Rayleigh time: diameter
// 0.8 mm against the paper's 4 mm) hitting a 4 mm grain: within the step's bound, or stopped
TEST(HardCase, SmallestAllowedGrainAgainstTheLargest) {
  const double r_small = 0.4e-3, r_big = kDiameter / 2;
  const double m_small = kDensity * 4.0 / 3 * M_PI * r_small * r_small * r_small, m_big = grain_mass();
  const double r_eff = r_small * r_big / (r_small + r_big), m_eff = m_small * m_big / (m_small + m_big);
  for (double v : {0.5, 1.0, 2.0}) {
    const auto ref = reference_head_on(v, r_eff, m_eff, 153e6, 3e4);
    for (const Step& st : kSteps) {
      const double dt = st.k * kDt;
      double err_max = 0, e_max = -1;
      int stopped = 0;
      for (int p = 0; p < kOnsetPhases; ++p) {
        const double gap = 1e-4 + (p + 0.5) / kOnsetPhases * v * dt;
        GrainState g;
        g.add(-r_small - 0.5 * gap, 0, 0, r_small, m_small, 0);
        g.add(r_big + 0.5 * gap, 0, 0, r_big, m_big, 0);
        g.vx[0] = v * m_big / (m_small + m_big);  // centre of mass at rest
        g.vx[1] = -v * m_small / (m_small + m_big);
        Engine e = free_grains(std::move(g), dt, st.scheme);
        try {
          e.run(static_cast<int>(2e-4 / (v * dt)) + 4 * static_cast<int>(ref.contact_time_s / dt) + 8);
          const double eo = restitution_out(e, v, false);
          e_max = std::max(e_max, eo);
          err_max = std::max(err_max, std::abs(eo - ref.restitution));
        } catch (const StabilityError&) {
          ++stopped;
        }
      }
      const double bound = verlet_bound(dt, ref.contact_time_s, ref.restitution);
      std::printf("%-13s 0.8 mm on 4 mm, v = %.1f m/s: %4.1f steps per contact, max e %.5f, max |e - e_ref| %.2e "
                  "(bound %.2e), stopped %d of %d\n", st.name, v, ref.contact_time_s / dt, e_max, err_max, bound, stopped,
                  kOnsetPhases);
      EXPECT_LE(err_max, bound) << st.name << " v=" << v;
    }
  }
}

}  // namespace
}  // namespace vd::testing
