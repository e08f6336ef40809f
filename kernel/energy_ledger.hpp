#pragma once

namespace vd {

// Energy bookkeeping of the contacts, kept by each partition and boundary and summed in a
// fixed order. With g the relative velocity at a contact, the work of all contact forces on
// the grains' motion is the integral of F.g plus, at a wall, of F.v_wall; so
//   d(KE + PE + blade KE) = contact_work + wall_work
//   dissipated = -contact_work - (elastic now - elastic at the start).
// The integrals are summed as velocity Verlet moves the grains: over a step, the mean of the
// forces at both ends against the half-step velocities, dt (F_n + F_n+1) / 2 . g(v_n+1/2),
// at the normals of each end (the torques' arms). Velocity Verlet's kinetic energy changes
// by exactly that plus a boundary term (dt^2/8m)(F_end^2 - F_start^2), and gravity's work is
// exactly minus the potential's change, so the budget closes to that boundary term and
// round-off: what the integration gets wrong shows in the dissipation, not in the closure.
// (At a checkpoint the half-step term of the forces before it is dropped, in the run that
// writes it and in the one that resumes it alike.)
struct EnergyLedger {
  double contact_work_j = 0;  // cumulative sum of F . g dt over all contacts
  double wall_work_j = 0;     // cumulative sum of F . v_wall dt: energy injected by the walls
  double elastic_j = 0;       // stored now: (2/5) k_n sqrt(R) xi^(5/2) + (1/2) k_t sqrt(R xi) |s|^2
  void add(const EnergyLedger& o) {
    contact_work_j += o.contact_work_j;
    wall_work_j += o.wall_work_j;
    elastic_j += o.elastic_j;
  }
};

}  // namespace vd
