// The grains' state in structure-of-arrays layout.
//
// Every per-grain array lives in this one struct and is listed once in for_each_array():
// permute() (Morton re-sort) and resize() go through that list, so an array added later
// cannot be forgotten by the sort. Grains keep a permanent id; slot_of_id maps it back to
// the grain's current slot, which changes at every re-sort.
#pragma once

#include <cstdint>
#include <vector>

#include "kernel/aligned.hpp"

namespace vd {

using GrainId = std::uint32_t;

struct GrainState {
  // position (m), velocity (m/s), angular velocity (rad/s)
  AlignedVector<double> x, y, z, vx, vy, vz, wx, wy, wz;
  // force (N) and torque (N m) of the current step
  AlignedVector<double> fx, fy, fz, tx, ty, tz;
  // resolved collision scheme only: the excess (N) of the resolved normal forces on a grain
  // over their elastic parts at the sample (ContactLawOutput::excess_n), and the
  // acceleration (m/s^2) (F - excess)/m of the last step, kept through the next force
  // evaluation (resolved_normal_force)
  AlignedVector<double> excess_fx, excess_fy, excess_fz, ax, ay, az;
  AlignedVector<double> radius_m, mass_kg, inv_mass, inv_inertia;
  // position at the last neighbour-list build, for the skin criterion
  AlignedVector<double> x_built, y_built, z_built;
  AlignedVector<std::int32_t> material;
  AlignedVector<GrainId> id;
  // id -> slot, indexed by permanent id
  std::vector<std::uint32_t> slot_of_id;

  std::size_t size() const { return x.size(); }

  template <class F>
  void for_each_array(F&& f) {
    f(x); f(y); f(z); f(vx); f(vy); f(vz); f(wx); f(wy); f(wz);
    f(fx); f(fy); f(fz); f(tx); f(ty); f(tz); f(excess_fx); f(excess_fy); f(excess_fz); f(ax); f(ay); f(az);
    f(radius_m); f(mass_kg); f(inv_mass); f(inv_inertia);
    f(x_built); f(y_built); f(z_built);
    f(material); f(id);
  }

  // Appends a grain at rest; returns its slot. Ids are 0..n-1 in order of addition.
  std::uint32_t add(double px, double py, double pz, double radius, double mass, int mat);

  // new slot s holds the grain that was at slot perm[s]
  void permute(const std::vector<std::uint32_t>& perm);

};

// the kinetic energy of the grain at slot i, of its translation and of its rotation (J)
inline double translational_energy_j(const GrainState& g, std::size_t i) {
  return 0.5 * g.mass_kg[i] * (g.vx[i] * g.vx[i] + g.vy[i] * g.vy[i] + g.vz[i] * g.vz[i]);
}
inline double rotational_energy_j(const GrainState& g, std::size_t i) {
  return 0.5 * (g.wx[i] * g.wx[i] + g.wy[i] * g.wy[i] + g.wz[i] * g.wz[i]) / g.inv_inertia[i];
}
// all the grains' kinetic energy, in slot order (J)
inline double kinetic_energy_j(const GrainState& g) {
  double e = 0;
  for (std::size_t i = 0; i < g.size(); ++i) e += translational_energy_j(g, i) + rotational_energy_j(g, i);
  return e;
}

}  // namespace vd
