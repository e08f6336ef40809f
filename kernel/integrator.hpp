// Velocity Verlet for the grains' translation and rotation, as LAMMPS's fix nve/sphere: a
// half kick with the forces at t and a drift to t + dt, then, once the forces at t + dt are
// known, the second half kick. Free functions over a partition's slot ranges: each thread
// integrates its own partition's grains and writes nothing else.
#pragma once

#include <cmath>
#include <cstdint>

#include "kernel/aligned.hpp"
#include "kernel/grains.hpp"
#include "kernel/neighbor_list.hpp"
#include "kernel/vec3.hpp"

namespace vd {

// The near lists' budgets (Engine::refresh_near), per slot: where each grain was when the
// lists were made, how far (m) it may move from there before they must be made again, and the
// budget its present speed would give it at the next making.
struct NearBudgets {
  AlignedVector<double> x, y, z, budget_m, next_budget_m;
};

// A budget is kNearHorizonSteps steps at the grain's own speed plus a margin for what its
// contacts and gravity add within them (horizon and margin chosen by measurement: a grain
// that a collision speeds up outruns its budget first, and the lists are made again).
inline constexpr double kNearHorizonSteps = 4;
inline constexpr double kNearSpeedMargin_m_s = 0.2;
inline double near_budget_m(double v2_m2_s2, double dt_s) {
  return kNearHorizonSteps * dt_s * (std::sqrt(v2_m2_s2) + kNearSpeedMargin_m_s);
}

// what the first half of a step found among a partition's grains
struct DriftReport {
  double moved2_m2 = 0;          // largest squared displacement from the positions at the list's build
  bool over_budget = false;      // a grain left its near-list budget
  double next_budget_max_m = 0;  // the largest of the grains' next budgets
  double power_w = 0;            // of the forces but gravity against the half-step velocities
  bool finite = true;            // every position and velocity is finite
  std::int64_t non_finite_slot = -1;  // if not, the first grain found with a non-finite one
};

// the half kick with the forces at t and the drift to t + dt; with `resolved`, first the
// grains' accelerations without their contacts' excess (GrainState::ax, the resolved scheme's)
DriftReport kick_drift(GrainState& g, const SlotRanges& owned, double dt_s, const Vec3& gravity_m_s2,
                       bool resolved, NearBudgets& near);

// the second half kick, with the forces at t + dt
void half_kick(GrainState& g, const SlotRanges& owned, double dt_s);

}  // namespace vd
