// Head-on impacts over the phase at which contact begins within a step. That phase decides
// the sign and size of a fixed-step scheme's restitution error; in a bed it is uniformly
// random, so a scheme is judged by the mean (the bias a bed feels) and the largest error
// (what one impact may get wrong) over the phases.
#pragma once

#include <algorithm>
#include <cmath>
#include <memory>

#include "geometry/walls.hpp"
#include "scenarios/impact_measurement.hpp"
#include "scenarios/small_scenes.hpp"

namespace vd::scenarios {

inline constexpr int kOnsetPhases = 16;

struct PhaseErrors {
  double mean = 0, max_abs = 0;
  bool all_over = true;  // every impact had ended when measured
};

// grains `g` in free space under `scheme`, with grain-grain coefficients `gg`
inline Engine free_grains(GrainState g, double dt, Collision scheme, const ContactCoefficients& gg = grain_grain()) {
  EngineSettings s = free_space(dt);
  s.collision = scheme;
  CoefficientTable table(1);
  table.set(0, 0, gg);
  return Engine(std::move(g), table, s);
}

// the same above the floor plane z = 0, grain-wall coefficients `gw`, moving with `floor`
inline Engine grains_on_floor(GrainState g, double dt, Collision scheme, const ContactCoefficients& gw = grain_wall(),
                              Vibration floor = {}) {
  Engine e = free_grains(std::move(g), dt, scheme);
  e.add_boundary(std::make_shared<Walls>(std::vector<WallShape>{PlaneWall{}}, floor, std::vector<ContactCoefficients>{gw}));
  return e;
}

// grain-grain at relative speed v, first touch at `phase` (0..1) of a step
inline Engine pair_at_phase(double v, double dt, Collision scheme, double phase) {
  return free_grains(two_grains(v, dt, grain_grain(), 0.0, 1e-4 + phase * v * dt).grains(), dt, scheme);
}

// a grain onto the flat floor at speed v
inline Engine wall_at_phase(double v, double dt, Collision scheme, double phase) {
  GrainState g;
  g.add(0, 0, kDiameter / 2 + 1e-4 + phase * v * dt, kDiameter / 2, grain_mass(), 0);
  g.vz[0] = -v;
  return grains_on_floor(std::move(g), dt, scheme);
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

// Oblique impacts: the kinetic energy (translation and rotation) an impact at `angle_rad`
// from head-on takes away. Most of a grain-grain impact's loss is the tangential spring's and
// Coulomb sliding's (at 0.1 m/s, 2.5 % of the energy at 20 degrees against 0.06 % head-on),
// and the tangential spring oscillates 2.3 times faster than the normal one (k_t / k_n and
// the reduced mass 2/7 m of a rolling contact), so it is the part of an impact a large step
// resolves worst.
inline Engine oblique_at_phase(double v, double angle_rad, double dt, Collision scheme, double phase, bool wall,
                               const ContactCoefficients& c) {
  const double gap = 1e-4 + phase * v * std::cos(angle_rad) * dt;
  if (wall) {
    GrainState g;
    g.add(0, 0, kDiameter / 2 + gap, kDiameter / 2, grain_mass(), 0);
    g.vx[0] = v * std::sin(angle_rad);
    g.vz[0] = -v * std::cos(angle_rad);
    return grains_on_floor(std::move(g), dt, scheme, c);
  }
  // the gap along the line of centres at closest approach is what the phase shifts
  return free_grains(two_grains(v, dt, c, kDiameter * std::sin(angle_rad), gap).grains(), dt, scheme, c);
}

// the fraction of the kinetic energy an oblique impact dissipates, run until four head-on
// contact times after the first touch
inline double oblique_loss(double v, double angle_rad, double dt, Collision scheme, double phase, bool wall,
                           const ContactCoefficients& c) {
  Engine e = oblique_at_phase(v, angle_rad, dt, scheme, phase, wall, c);
  const double e0 = kinetic_energy_j(e.grains());
  const double r_eff = wall ? kDiameter / 2 : kDiameter / 4, m_eff = wall ? grain_mass() : grain_mass() / 2;
  const double vn = v * std::cos(angle_rad);
  const double tc = hertz_contact_time(vn, r_eff, m_eff, c.kn_pa);
  e.run(static_cast<std::uint64_t>((1e-4 + 2 * vn * dt) / (vn * dt) + 4 * tc / dt) + 8);
  return 1 - kinetic_energy_j(e.grains()) / e0;
}

// The relative error of that loss over kOnsetPhases onset phases, against the same engine at
// dt_ref = 1.35e-5 / 64 s (the reference; Verlet: the loss converges at second order, so its
// own error is ~(1/64)^2 of the one at 1.35e-5 s)
inline double oblique_loss_reference(double v, double angle_rad, bool wall, const ContactCoefficients& c) {
  return oblique_loss(v, angle_rad, kDt / 64, Collision::verlet, 0.5, wall, c);
}
inline PhaseErrors oblique_loss_errors(double v, double angle_rad, double dt, Collision scheme, bool wall,
                                       const ContactCoefficients& c, double ref) {
  PhaseErrors r;
  for (int k = 0; k < kOnsetPhases; ++k) {
    const double err = oblique_loss(v, angle_rad, dt, scheme, (k + 0.5) / kOnsetPhases, wall, c) / ref - 1;
    r.mean += err / kOnsetPhases;
    r.max_abs = std::max(r.max_abs, std::abs(err));
  }
  return r;
}
inline PhaseErrors oblique_loss_errors(double v, double angle_rad, double dt, Collision scheme, bool wall,
                                       const ContactCoefficients& c) {
  return oblique_loss_errors(v, angle_rad, dt, scheme, wall, c, oblique_loss_reference(v, angle_rad, wall, c));
}
// the same with the scene's coefficients
inline PhaseErrors oblique_loss_errors(double v, double angle_rad, double dt, Collision scheme, bool wall) {
  return oblique_loss_errors(v, angle_rad, dt, scheme, wall, wall ? grain_wall() : grain_grain());
}

// The loss over the impacts of a gas: the impact parameter b uniform over the disc of radius
// 2R (or R on a wall), so sin^2 of the angle uniform, at kImpactAngles angles, each over
// kOnsetPhases phases; `mean` is the aggregate relative error sum(loss - ref) / sum(ref),
// the energy such impacts dissipate too much, and `max_abs` the largest |relative error of
// one angle's mean loss| (the single 20 degree impact sits near the worst, at the
// stick-slip boundary). Scene coefficients; references as oblique_loss_errors.
inline constexpr int kImpactAngles = 8;
inline PhaseErrors oblique_loss_over_impact_parameters(double v, double dt, Collision scheme, bool wall) {
  const ContactCoefficients c = wall ? grain_wall() : grain_grain();
  double excess = 0, total = 0;
  PhaseErrors r;
  for (int a = 0; a < kImpactAngles; ++a) {
    const double angle_rad = std::asin(std::sqrt((a + 0.5) / kImpactAngles));
    const double ref = oblique_loss_reference(v, angle_rad, wall, c);
    const double mean_error = oblique_loss_errors(v, angle_rad, dt, scheme, wall, c, ref).mean;  // of the phases' mean loss
    excess += ref * mean_error;
    total += ref;
    r.max_abs = std::max(r.max_abs, std::abs(mean_error));
  }
  r.mean = excess / total;
  return r;
}

// A grain falling at v onto the floor vibrating as the paper's container (Gamma 39.8 at
// 200 Hz unless told), no gravity: the kinetic energy it leaves with, over kFloorPhases
// phases of the floor's motion at the impact (spread by the drop height over one period).
// The floor is where a vibrated bed gets all its energy, so a bias here is a bias of the
// bed's kinetic energy.
inline constexpr int kFloorPhases = 32;
inline constexpr Vibration kPaperFloor{0.2472e-3, 200.0};

inline double floor_bounce_energy_j(double v, double drop_m, double dt, Collision scheme, Vibration floor) {
  GrainState g;
  g.add(0, 0, kDiameter / 2 + floor.amplitude_m + 2e-4 + drop_m, kDiameter / 2, grain_mass(), 0);
  g.vz[0] = -v;
  Engine e = grains_on_floor(std::move(g), dt, scheme, grain_wall(), floor);
  // until the grain is 50 um clear of the floor after touching it: out of the resolved
  // scheme's reach, and before the floor, faster than the slow grains, can catch it again
  bool touched = false;
  for (std::uint64_t k = 0; k < static_cast<std::uint64_t>(0.02 / dt); ++k) {
    e.step();
    const double gap = e.grains().z[0] - floor.offset_z(e.time_s()) - kDiameter / 2;
    touched = touched || gap < 0;
    if (touched && gap > 5e-5) break;
  }
  return kinetic_energy_j(e.grains());
}

inline double floor_drop_m(double v, Vibration floor, int phase) {
  const double period_s = floor.frequency_hz > 0 ? 1 / floor.frequency_hz : 5e-3;
  return v * period_s * phase / kFloorPhases;
}

// The converged outcomes, one per floor phase: the resolved scheme at dt / 16 (second order
// on the damped floor, where Verlet is first order by its damping's half-step lag: at dt / 64
// Verlet is still ~4e-4 off at 0.3 m/s, as much as the resolved scheme at dt)
inline std::vector<double> floor_bounce_references(double v, Vibration floor) {
  std::vector<double> ref(kFloorPhases);
  for (int k = 0; k < kFloorPhases; ++k)
    ref[k] = floor_bounce_energy_j(v, floor_drop_m(v, floor, k), kDt / 16, Collision::resolved, floor);
  return ref;
}

// the error of the kinetic energy out, relative to its mean over the floor's phases (some
// phases leave the grain almost at rest): mean (the bias of the energy a bed receives) and
// largest |.| over the phases
inline PhaseErrors floor_bounce_errors(double v, double dt, Collision scheme, Vibration floor,
                                       const std::vector<double>& ref) {
  double ref_mean = 0;
  for (double e : ref) ref_mean += e / kFloorPhases;
  PhaseErrors r;
  for (int k = 0; k < kFloorPhases; ++k) {
    const double err = (floor_bounce_energy_j(v, floor_drop_m(v, floor, k), dt, scheme, floor) - ref[k]) / ref_mean;
    r.mean += err / kFloorPhases;
    r.max_abs = std::max(r.max_abs, std::abs(err));
  }
  return r;
}

// A three-body chain: grain B falls at v onto grain A, which rests on the static floor
// (gravity off, A just clear of it): B's impact drives A into the floor while both contacts
// last. A resolved contact holds the other forces on its two grains at their last
// evaluation over its step, exact for a binary impact (they vanish) but lagging here, where
// each contact's force is the other's "other force". The kinetic energy out over in, mean
// over kOnsetPhases phases of B's onset, relative to the resolved scheme at dt / 32 (Verlet
// at dt / 64 agrees within its first-order error on the damped floor, 1e-4 at 0.3 m/s).
inline double chain_energy_ratio(double v, double dt, Collision scheme, double phase) {
  GrainState g;
  const double R = kDiameter / 2;
  g.add(0, 0, R + 1e-6, R, grain_mass(), 0);
  g.add(0, 0, R + 1e-6 + kDiameter + 1e-4 + phase * v * dt, R, grain_mass(), 0);
  g.vz[1] = -v;
  Engine e = grains_on_floor(std::move(g), dt, scheme);
  const double e0 = kinetic_energy_j(e.grains());
  e.run(static_cast<std::uint64_t>(3e-3 / dt));  // every contact is over by then
  return kinetic_energy_j(e.grains()) / e0;
}

inline PhaseErrors chain_errors(double v, double dt, Collision scheme) {
  double ref = 0;
  for (int k = 0; k < kOnsetPhases; ++k) ref += chain_energy_ratio(v, kDt / 32, Collision::resolved, (k + 0.5) / kOnsetPhases) / kOnsetPhases;
  PhaseErrors r;
  for (int k = 0; k < kOnsetPhases; ++k) {
    const double err = chain_energy_ratio(v, dt, scheme, (k + 0.5) / kOnsetPhases) / ref - 1;
    r.mean += err / kOnsetPhases;
    r.max_abs = std::max(r.max_abs, std::abs(err));
  }
  return r;
}

// Newton's cradle: a grain at v onto two at rest and touching, in line, in free space,
// frictionless and undamped, so that the kinetic energy once the grains are apart again
// equals the energy in. Each contact's force is the other's "other force" while both last:
// the case the resolved flows, which hold the other forces over their step, do not make
// exact. Returns the energy out over in minus one, over kOnsetPhases phases of the first
// touch; all_over: every gap open again at the end.
inline PhaseErrors cradle_energy_errors(double v, double dt, Collision scheme) {
  ContactCoefficients c = grain_grain();
  c.gamma_n = c.gamma_t = c.mu = 0;
  PhaseErrors r;
  for (int k = 0; k < kOnsetPhases; ++k) {
    const double R = kDiameter / 2, gap = 1e-5 + (k + 0.5) / kOnsetPhases * v * dt;
    GrainState g;
    g.add(-(kDiameter + gap), 0, 0, R, grain_mass(), 0);
    g.vx[0] = v;
    g.add(0, 0, 0, R, grain_mass(), 0);
    g.add(kDiameter, 0, 0, R, grain_mass(), 0);
    Engine e = free_grains(std::move(g), dt, scheme, c);
    const double e0 = kinetic_energy_j(e.grains());
    e.run(static_cast<std::uint64_t>((gap / v + 4e-3) / dt));
    const GrainState& out = e.grains();
    const double x0 = out.x[out.slot_of_id[0]], x1 = out.x[out.slot_of_id[1]], x2 = out.x[out.slot_of_id[2]];
    r.all_over = r.all_over && x1 - x0 > kDiameter && x2 - x1 > kDiameter;
    const double err = kinetic_energy_j(out) / e0 - 1;
    r.mean += err / kOnsetPhases;
    r.max_abs = std::max(r.max_abs, std::abs(err));
  }
  return r;
}

}  // namespace vd::scenarios
