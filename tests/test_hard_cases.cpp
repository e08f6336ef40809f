// Hard cases at the steps the shipped scenes and sweeps use (Verlet at the paper's dt, the
// resolved scheme at dt and 3 dt): impacts up to 20 m/s, grain-grain and onto a wall,
// grazing wall impacts at 1-89 degrees, the smallest grain a scene allows against the
// largest, a grain pinched between the vibrating container and the blade. Each impact either ends within the error of a Verlet step of its size, or is
// stopped by the stability guard with its message. The numbers printed are the measurement
// behind docs/physics.md's table of the speeds at which an impact may leave faster than it came.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "geometry/blade.hpp"
#include "scenarios/impact_measurement.hpp"
#include "scenarios/phase_impacts.hpp"
#include "tools/scene.hpp"
#include "tools/world.hpp"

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
          const double k0 = kinetic_energy_j(e.grains());
          e.run(static_cast<int>((1e-4 + 2 * v * dt) / (v * std::sin(a) * dt)) + 400);
          EXPECT_GT(e.grains().vz[0], 0.0) << "the impact must be over: " << st.name << " " << deg << " deg";
          worst = std::max(worst, kinetic_energy_j(e.grains()) / k0);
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

// A grain pinched between the vibrating container and the blade, which does not vibrate: on
// the blade's top face 0.05 mm under the lid, and on the funnel 0.05 mm under the blade's
// lower edge. Each cycle the container drives it into the blade by up to the amplitude
// (0.247 mm at Gamma = 39.8) less the gap. The step must resolve the pinch: the overlap stays
// within that squeeze (measured: each of the two like contacts takes half), the grain stays
// in the container, and the contacts dissipate (a net gain would be the step's error making
// energy). The guard must not stop it: the squeeze is a tenth of a radius.
struct Pinch {
  double squeeze_m = 0;  // the amplitude less the gap: the deepest the two contacts can be together
  double deepest_m = 0, dissipated_j = 0, fed_j = 0, fastest_m_s = 0;
  bool stopped = false;
};

Pinch pinch(bool under_lid, const Step& st) {
  Scene s = load_scene(VD_SOURCE_DIR "/scenes/paper-blade/blade_N300_G39.8.toml").with_time_step(st.k * kDt);
  s.collision = st.scheme;
  const double r = s.grains.diameter_m / 2, m = s.grains.density_kg_m3 * 4.0 / 3 * M_PI * r * r * r;
  const double gap = 5e-5, x = 0.008;  // on the blade's long axis, 8 mm out
  const int steel = s.material_id(s.grains.material);
  GrainState g;
  if (under_lid) {
    s.blade->z_bottom_m = s.container->height_m - 2 * r - gap - s.blade->height_m;
    g.add(x, 0, s.blade->z_bottom_m + s.blade->height_m + r, r, m, steel);
  } else {  // resting on the cone (slope D / R), its top a gap under the blade
    const double slope = s.container->funnel_depth_m / s.container->radius_m, a = std::atan(slope);
    const double z = slope * (x + r * std::sin(a)) + r * std::cos(a);
    s.blade->z_bottom_m = z + r + gap;
    g.add(x, 0, z, r, m, steel);
  }
  World w = make_world(s, std::move(g), 0.0);
  Engine& e = *w.engine;
  e.compute_forces();
  const EnergyLedger l0 = e.energy();
  Pinch out;
  out.squeeze_m = s.vibration_amplitude_m - gap;
  const std::uint64_t per_cycle = static_cast<std::uint64_t>(std::llround(1.0 / (s.vibration_frequency_hz * s.dt_s)));
  try {
    for (int k = 0; k < 100 * 16; ++k) {  // 100 cycles, looked at 16 times a cycle (the squeeze is slow)
      e.run(per_cycle / 16);
      const GrainState& gs = e.grains();
      out.deepest_m = std::max(out.deepest_m, e.deepest_boundary_overlap() * r);
      out.fastest_m_s = std::max(out.fastest_m_s, std::sqrt(gs.vx[0] * gs.vx[0] + gs.vy[0] * gs.vy[0] + gs.vz[0] * gs.vz[0]));
      EXPECT_LT(std::hypot(gs.x[0], gs.y[0]), s.container->radius_m);
      EXPECT_GT(gs.z[0], -s.vibration_amplitude_m);
      EXPECT_LT(gs.z[0], s.container->height_m + s.vibration_amplitude_m);
    }
  } catch (const StabilityError& err) {
    out.stopped = true;
    const std::string what = err.what();
    EXPECT_NE(what.find("overlap"), std::string::npos) << what;
    return out;
  }
  const EnergyLedger l = e.energy();
  out.fed_j = l.wall_work_j - l0.wall_work_j;
  out.dissipated_j = -(l.contact_work_j - l0.contact_work_j) - (l.elastic_j - l0.elastic_j);
  return out;
}

TEST(HardCase, AGrainPinchedBetweenTheContainerAndTheBlade) {
  for (bool under_lid : {true, false})
    for (const Step& st : kSteps) {
      const Pinch p = pinch(under_lid, st);
      const char* where = under_lid ? "blade top / lid" : "funnel / blade edge";
      std::printf("%-13s %-20s: deepest overlap %.3f mm, fastest %.3f m/s, walls fed %.3g J, contacts dissipated %.3g J%s\n",
                  st.name, where, p.deepest_m * 1e3, p.fastest_m_s, p.fed_j, p.dissipated_j,
                  p.stopped ? " (stopped by the guard)" : "");
      EXPECT_FALSE(p.stopped) << st.name << " " << where;  // a 10 % overlap is well within the guard's 25 %
      EXPECT_LT(p.deepest_m, p.squeeze_m) << st.name << " " << where;
      EXPECT_GT(p.dissipated_j, 0.0) << st.name << " " << where;
    }
}

}  // namespace
}  // namespace vd::testing
