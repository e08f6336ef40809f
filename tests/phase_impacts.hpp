// Head-on impacts over the phase at which contact begins within a step. That phase decides
// the sign and size of a fixed-step scheme's restitution error; in a bed it is uniformly
// random, so a scheme is judged by the mean (the bias a bed feels) and the largest error
// (what one impact may get wrong) over the phases.
#pragma once

#include <algorithm>
#include <cmath>
#include <memory>

#include "geometry/walls.hpp"
#include "tests/impact_measurement.hpp"
#include "tests/scenes_for_tests.hpp"

namespace vd::testing {

inline constexpr int kOnsetPhases = 16;

struct PhaseErrors {
  double mean = 0, max_abs = 0;
  bool all_over = true;  // every impact had ended when measured
};

// grain-grain at relative speed v, first touch at `phase` (0..1) of a step
inline Engine pair_at_phase(double v, double dt, Collision scheme, double phase) {
  GrainState g = two_grains(v, dt, grain_grain(), 0.0, 1e-4 + phase * v * dt).grains();
  EngineSettings s = free_space(dt);
  s.collision = scheme;
  CoefficientTable table(1);
  table.set(0, 0, grain_grain());
  return Engine(std::move(g), table, s);
}

// a grain onto the flat floor at speed v
inline Engine wall_at_phase(double v, double dt, Collision scheme, double phase) {
  GrainState g;
  g.add(0, 0, kDiameter / 2 + 1e-4 + phase * v * dt, kDiameter / 2, grain_mass(), 0);
  g.vz[0] = -v;
  EngineSettings s = free_space(dt);
  s.collision = scheme;
  Engine e(std::move(g), CoefficientTable(1), s);
  e.add_boundary(std::make_shared<Walls>(std::vector<WallShape>{PlaneWall{}}, Vibration{},
                                         std::vector<ContactCoefficients>{grain_wall()}));
  return e;
}

// restitution e - e_ref against the converged reference, over kOnsetPhases phases; each run
// goes on for four contact times after the first touch
inline PhaseErrors restitution_errors(double v, double dt, Collision scheme, bool wall) {
  const double r_eff = wall ? kDiameter / 2 : kDiameter / 4, m_eff = wall ? grain_mass() : grain_mass() / 2;
  const ContactCoefficients c = wall ? grain_wall() : grain_grain();
  const auto ref = reference_head_on(v, r_eff, m_eff, c.kn_pa, c.gamma_n);
  PhaseErrors r;
  for (int k = 0; k < kOnsetPhases; ++k) {
    const double phase = (k + 0.5) / kOnsetPhases;
    Engine e = wall ? wall_at_phase(v, dt, scheme, phase) : pair_at_phase(v, dt, scheme, phase);
    e.run(static_cast<int>((1e-4 + 2 * v * dt) / (v * dt)) + 4 * static_cast<int>(ref.contact_time_s / dt) + 8);
    const GrainState& g = e.grains();
    double e_out, gap;
    if (wall) {
      e_out = g.vz[0] / v;
      gap = g.z[0] - g.radius_m[0];
    } else {
      e_out = -(g.vx[g.slot_of_id[0]] - g.vx[g.slot_of_id[1]]) / v;
      gap = std::abs(g.x[1] - g.x[0]) - g.radius_m[0] - g.radius_m[1];
    }
    r.all_over = r.all_over && gap > 2 * v * dt;
    const double err = e_out - ref.restitution;
    r.mean += err / kOnsetPhases;
    r.max_abs = std::max(r.max_abs, std::abs(err));
  }
  return r;
}

}  // namespace vd::testing
