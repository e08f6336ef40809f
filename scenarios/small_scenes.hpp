// Small hand-built scenes shared by the physics tests and the benchmarks: two grains in free
// space, a grain against a plane wall, with the coefficients of docs/physics.md.
#pragma once

#include <cmath>
#include <memory>

#include "geometry/walls.hpp"
#include "kernel/engine.hpp"

namespace vd::scenarios {

inline constexpr double kDt = 1.35e-5;
inline constexpr double kDiameter = 0.004;
inline constexpr double kDensity = 8057.219;  // as the LAMMPS deck: 0.27 g per grain
inline double grain_mass() { return kDensity * M_PI * kDiameter * kDiameter * kDiameter / 6; }

inline ContactCoefficients grain_grain() { return {153e6, 355e6, 3e4, 1e4, 0.5}; }
inline ContactCoefficients grain_wall() { return {61.1e6, 132e6, 3e7, 1e5, 0.5}; }

inline EngineSettings free_space(double dt_s) {
  EngineSettings s;
  s.dt_s = dt_s;
  s.gravity_m_s2 = {0, 0, 0};
  return s;
}

// two grains on the x axis approaching at relative speed v, surface gap `gap`,
// offset b sideways (y) for oblique impacts: the set-up of lammps/decks/in.twoparticle
inline Engine two_grains(double v, double dt_s, ContactCoefficients c, double b = 0.0,
                         double gap = 1e-4) {
  GrainState g;
  const double hx = 0.5 * std::sqrt((kDiameter + gap) * (kDiameter + gap) - b * b);
  g.add(-hx, -0.5 * b, 0, kDiameter / 2, grain_mass(), 0);
  g.add(hx, 0.5 * b, 0, kDiameter / 2, grain_mass(), 0);
  g.vx[0] = 0.5 * v;
  g.vx[1] = -0.5 * v;
  CoefficientTable table(1);
  table.set(0, 0, c);
  return Engine(std::move(g), table, free_space(dt_s));
}

// one grain above the floor plane z = 0, moving with (vx, 0, -vn), surface gap `gap`
inline Engine grain_on_plane(double vn, double vt, double dt_s, ContactCoefficients c,
                             double gap = 1e-4, Vec3 gravity = {0, 0, 0}) {
  GrainState g;
  g.add(0, 0, kDiameter / 2 + gap, kDiameter / 2, grain_mass(), 0);
  g.vx[0] = vt;
  g.vz[0] = -vn;
  EngineSettings s = free_space(dt_s);
  s.gravity_m_s2 = gravity;
  Engine e(std::move(g), CoefficientTable(1), s);
  e.add_boundary(std::make_shared<Walls>(std::vector<WallShape>{PlaneWall{}}, Vibration{},
                                         std::vector<ContactCoefficients>{c}));
  return e;
}

}  // namespace vd::scenarios
