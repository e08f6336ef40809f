// The Hertz-Mindlin contact law with tangential history (SPEC.md section 2), written once.
//
// Semantics are those of LAMMPS `pair gran/hertz/history` (dampflag 1, limit_damping off):
// the shear history integrates the tangential relative velocity, is projected back onto the
// tangent plane as the normal turns, and is rewritten by the Coulomb cap so that it stays
// consistent with the capped force. The damped normal force is not clipped: it may turn
// attractive at the end of a fast separation, exactly as in LAMMPS.
//
// The function is stateless and templated on the number type so that the scalar reference
// loop and the SIMD loop evaluate the same expressions. It has no branches: the cap is a
// select, so a batch of lanes takes it lane by lane.
//
// Two collision schemes (a scene option). `verlet` samples the normal force at the step's
// positions, as LAMMPS does. At dt = 1.35e-5 s an impact lasts about 20 steps and the Hertz
// force is not smooth at first touch (its third derivative in the overlap is singular
// there), so each impact's restitution carries an error of the size of its physical loss
// (SPEC.md section 2) whose sign depends on where in a step the contact began. `resolved`
// applies instead the normal force averaged over the step's interval [t - dt/2, t + dt/2],
// integrated along the pair's own normal motion through the sampled overlap: the exact
// impulse of a binary collision whatever its phase, to the neglect of the other forces on
// the two grains during one step (bench/results/speed_error_*.md has the numbers). Pairs
// just before or after contact (overlap > -reach) take part: the step's interval may hold
// part of their contact.
#pragma once

#include <cmath>

#include "kernel/vec3.hpp"

namespace vd {

inline double select(bool c, double a, double b) { return c ? a : b; }
inline float select(bool c, float a, float b) { return c ? a : b; }

// Coefficients of one pair of materials (SI: k in Pa, gamma in 1/(s m), mu dimensionless).
struct ContactCoefficients {
  double kn_pa = 0, kt_pa = 0, gamma_n = 0, gamma_t = 0, mu = 0;
};

template <class T>
struct ContactLawInput {
  T overlap_m;        // xi = R_i + R_j - |r_i - r_j| > 0
  T r_eff_m;          // R_i R_j / (R_i + R_j); R_i for a flat wall
  T m_eff_kg;         // m_i m_j / (m_i + m_j); m_i for a wall
  Vec3T<T> n;         // unit normal, from j (or the wall) towards i
  Vec3T<T> g;         // relative velocity of i against j at the contact point
  // resolved scheme: d2 xi/dt2 at the last evaluation from all forces on both bodies,
  // -(a_i - a_j) . n (m/s^2)
  T xi_ddot_last{};
};

template <class T>
struct ContactLawOutput {
  Vec3T<T> force;         // on i (j receives the opposite)
  Vec3T<T> tangential;    // tangential part of force, for the torques -R n x F_t
  T normal_force_n;       // signed magnitude along n (positive = repulsive)
};

enum class Collision { verlet, resolved };

// sub-steps per half step of the resolved normal force: 2 bring the restitution error at
// the paper's dt from ~3e-4 to ~1e-5 (4 to ~5e-7, for twice the cost)
inline constexpr int kResolvedSubsteps = 2;

// Hertz normal force (positive = repulsive) at overlap xi and overlap rate xi_dot = -g.n;
// zero out of contact
template <class T>
inline T hertz_normal_force(const T& xi, const T& xi_dot, const T& r_eff, const T& m_eff,
                            const T& kn, const T& gamma_n) {
  using std::sqrt;
  const T pos = select(xi > T(0), xi, T(0));
  return sqrt(r_eff * pos) * (kn * pos + m_eff * gamma_n * xi_dot);
}

// The mean normal force over [t - dt/2, t + dt/2] of the pair's one-dimensional normal
// motion through the overlap xi at t: integrated forwards to t + dt/2 and backwards to
// t - dt/2 by kResolvedSubsteps velocity-Verlet sub-steps each. The motion feels the pair's
// own force and, held constant over the step, what the other forces did to the overlap at
// the last evaluation: a_other = xi_ddot_last + F_own(xi_last)/m, with xi_last = xi - dt
// xi_dot_half the overlap one step back (the pair's own part there taken at that overlap).
// The overlap rate at t is then xi_dot_half + (dt/2)(a_other - F_own(xi)/m). A binary
// impact has a_other ~ 0; a grain resting under a load has F_own/m = a_other, and its
// overlap stays the static one.
template <class T>
inline T resolved_normal_force(const T& xi, const T& xi_dot_half, const T& xi_ddot_last, const T& r_eff,
                               const T& m_eff, const T& kn, const T& gamma_n, const T& dt_s) {
  const T inv_m = T(1) / m_eff;
  const T f_sample = hertz_normal_force(xi, xi_dot_half, r_eff, m_eff, kn, gamma_n);
  const T f_last = hertz_normal_force(xi - dt_s * xi_dot_half, xi_dot_half, r_eff, m_eff, kn, gamma_n);
  const T a_other = xi_ddot_last + inv_m * f_last;
  const T rate = xi_dot_half + T(0.5) * dt_s * (a_other - inv_m * f_sample);
  const T f_start = hertz_normal_force(xi, rate, r_eff, m_eff, kn, gamma_n);
  const T h = dt_s * T(0.5 / kResolvedSubsteps);
  const T half_h(T(0.5) * h);
  T impulse(0);
  for (int direction = 1; direction >= -1; direction -= 2) {
    // s runs with time forwards, against it backwards; d xi/ds = v, d2 xi/ds2 = a_other - F/m
    const T sign(direction);
    T x = xi, v = sign * rate, f = f_start;
    for (int k = 0; k < kResolvedSubsteps; ++k) {
      const T v_half = v + half_h * (a_other - inv_m * f);
      x = x + h * v_half;
      const T f_next = hertz_normal_force(x, sign * v_half, r_eff, m_eff, kn, gamma_n);
      v = v_half + half_h * (a_other - inv_m * f_next);
      impulse = impulse + T(0.5) * h * (f + f_next);
      f = f_next;
    }
  }
  return impulse / dt_s;
}

// How a step evaluates its contacts: the scheme, and for `resolved` the gap (m) below which a
// pair apart at the sample may still touch within the step (the engine's bound on the
// approach speed times dt).
struct ContactStep {
  double dt_s = 0;
  Collision scheme = Collision::verlet;
  double reach_m = 0;
  double grain_moved_m = 0;  // bound on any grain's displacement since the lists were built

  // Whether a pair whose surfaces are gap_m apart (negative: overlapping) takes part in this
  // step's contact evaluation: touching, or (resolved) within reach and able to close the
  // gap within the step at its relative speed, squared by speed2() only when needed (half a
  // step at that speed, twice that for its acceleration).
  template <class Speed2>
  bool takes_part(double gap_m, Speed2&& speed2) const {
    return gap_m < 0 || (gap_m < reach_m && gap_m * gap_m < speed2() * dt_s * dt_s);
  }
};

// Advances the shear history `shear` (m) by one step dt_s and returns the force on i.
// With Collision::verlet the overlap must be positive; with resolved it may be down to
// -reach, and a pair out of contact keeps no history.
template <Collision scheme = Collision::verlet, class T>
inline ContactLawOutput<T> hertz_mindlin(const ContactLawInput<T>& in, Vec3T<T>& shear,
                                         const T& dt_s, const T& kn, const T& kt,
                                         const T& gamma_n, const T& gamma_t, const T& mu) {
  using std::abs;
  using std::sqrt;
  const T g_normal = dot(in.g, in.n);
  const Vec3T<T> g_t = in.g - g_normal * in.n;
  T poly_hertz, fn;
  if constexpr (scheme == Collision::verlet) {
    poly_hertz = sqrt(in.r_eff_m * in.overlap_m);
    fn = poly_hertz * (kn * in.overlap_m - in.m_eff_kg * gamma_n * g_normal);
  } else {
    const auto touching = in.overlap_m > T(0);
    poly_hertz = sqrt(in.r_eff_m * select(touching, in.overlap_m, T(0)));
    fn = resolved_normal_force(in.overlap_m, T(-1) * g_normal, in.xi_ddot_last, in.r_eff_m, in.m_eff_kg, kn, gamma_n,
                               dt_s);
  }

  // history: integrate, then rotate back into the tangent plane (a pair out of contact
  // has poly_hertz = 0: no tangential force, and its history is dropped below)
  shear = shear + dt_s * g_t;
  shear = shear - dot(shear, in.n) * in.n;
  const T damp_t = in.m_eff_kg * gamma_t;
  Vec3T<T> ft = T(-1) * poly_hertz * (kt * shear + damp_t * g_t);

  // Coulomb cap: |F_t| <= mu |F_n|; the history is rewritten so that kt s + m gamma_t g_t
  // scales with the force (LAMMPS's rescaling), which keeps the next step's force on the cone.
  const T ft_mag = sqrt(dot(ft, ft));
  const T ft_max = mu * abs(fn);
  const auto capped = ft_mag > ft_max;
  const T scale = select(capped, ft_max / select(capped, ft_mag, T(1)), T(1));
  const T damp_over_kt = select(kt > T(0), damp_t / select(kt > T(0), kt, T(1)), T(0));
  shear = scale * shear + ((scale - T(1)) * damp_over_kt) * g_t;
  ft = scale * ft;
  if constexpr (scheme == Collision::resolved) {
    const auto touching = in.overlap_m > T(0);
    shear = Vec3T<T>{select(touching, shear.x, T(0)), select(touching, shear.y, T(0)),
                     select(touching, shear.z, T(0))};
  }

  return {fn * in.n + ft, ft, fn};
}

// The law for a boundary's scalar loop (walls, blade), with the scheme of this step.
inline ContactLawOutput<double> hertz_mindlin(const ContactStep& step, const ContactLawInput<double>& in,
                                              Vec3& shear, const ContactCoefficients& c) {
  if (step.scheme == Collision::resolved)
    return hertz_mindlin<Collision::resolved>(in, shear, step.dt_s, c.kn_pa, c.kt_pa, c.gamma_n, c.gamma_t, c.mu);
  return hertz_mindlin(in, shear, step.dt_s, c.kn_pa, c.kt_pa, c.gamma_n, c.gamma_t, c.mu);
}

// Energy (J) stored in a contact of overlap xi (none apart) and squared shear history s2:
// the normal spring's (2/5) k_n sqrt(R) xi^(5/2) and the tangential (1/2) k_t sqrt(R xi) s^2.
inline double stored_elastic_energy_j(double r_eff_m, double overlap_m, double kn, double kt, double shear2) {
  const double xi = overlap_m > 0 ? overlap_m : 0.0;
  return std::sqrt(r_eff_m * xi) * (0.4 * kn * xi * xi + 0.5 * kt * shear2);
}

}  // namespace vd
