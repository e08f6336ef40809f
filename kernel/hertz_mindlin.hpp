// The Hertz-Mindlin contact law with tangential history (docs/physics.md: the contact law), written once.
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
// (docs/physics.md: the contact law) whose sign depends on where in a step the contact began. `resolved`
// applies instead the normal force averaged over [t - dt, t + dt] with a triangle weight,
// integrated along the pair's own normal motion through the sampled overlap: the force with
// which Verlet's next positions are those of the exact binary collision whatever its phase
// (its impulse and its duration), to the neglect of the change of the other forces on the
// two grains during the step (bench/results/speed_error_*.md has the numbers). Pairs just
// before or after contact (overlap > -reach) take part: the interval may hold part of their
// contact.
#pragma once

#include <cmath>
#include <limits>

#include "kernel/vec3.hpp"

namespace vd {

inline double select(bool c, double a, double b) { return c ? a : b; }
inline float select(bool c, float a, float b) { return c ? a : b; }
inline bool all(bool c) { return c; }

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
  // resolved scheme: d2 xi/dt2 at the last evaluation, -(a_i - a_j) . n (m/s^2), from the
  // kept accelerations (resolved_normal_force)
  T xi_ddot_last{};
  // resolved: the other forces' part of it one evaluation earlier (ContactLawOutput::a_other),
  // NaN if the pair did not take part then
  T a_other_last = T(std::numeric_limits<double>::quiet_NaN());
  // resolved: the mass of the pair's own normal motion, m_eff where 0. A body that turns
  // away under the contact (the blade) adds its recoil: 1 / (1 / m_i + lambda^2 / I). The
  // law's damping keeps m_eff (docs/physics.md: the contact law).
  T m_motion_kg = T(0);
};

template <class T>
struct ContactLawOutput {
  Vec3T<T> force;         // on i (j receives the opposite)
  Vec3T<T> tangential;    // tangential part of force, for the torques -R n x F_t
  T normal_force_n;       // signed magnitude along n (positive = repulsive)
  // resolved: normal_force_n minus the elastic force k_n sqrt(R xi) xi at the sample, which
  // the engine takes out of the accelerations it keeps for the next step; 0 for verlet
  T excess_n{};
  // resolved: the other forces' part of d2 xi/dt2 at the last evaluation, for the next step's
  // a_other_last
  T a_other{};
  // energy stored in the contact after the step (J): the normal spring's
  // (2/5) k_n sqrt(R) xi^(5/2) and the tangential (1/2) k_t sqrt(R xi) s^2, with the
  // tangential stiffness the step applies; none apart
  T elastic_j{};
};

enum class Collision { verlet, resolved };

// velocity-Verlet sub-steps per step and direction of the resolved normal force (below):
// 4 keep the two-body errors at 3 dt under Verlet's at dt (bench/results/speed_error_*.md)
inline constexpr int kResolvedSubsteps = 4;

// Hertz normal force (positive = repulsive) at overlap xi and overlap rate xi_dot = -g.n;
// zero out of contact
template <class T>
inline T hertz_normal_force(const T& xi, const T& xi_dot, const T& r_eff, const T& m_eff,
                            const T& kn, const T& gamma_n) {
  using std::sqrt;
  const T pos = select(xi > T(0), xi, T(0));
  return sqrt(r_eff * pos) * (kn * pos + m_eff * gamma_n * xi_dot);
}

// What the other forces did to the overlap at the last evaluation: xi_ddot_last +
// E(xi - dt xi_dot_half)/m, with m the mass of the pair's normal motion, where the engine
// keeps the accelerations with each resolved contact's elastic part E = k_n sqrt(R xi) xi at
// its sample in place of the force it applied (ContactLawOutput::excess_n), so that a binary
// impact has none exactly and a grain resting under a load keeps its static overlap.
template <class T>
inline T other_forces_part(const T& xi, const T& xi_dot_half, const T& xi_ddot_last, const T& r_eff, const T& m_motion,
                           const T& kn, const T& dt_s) {
  return xi_ddot_last + hertz_normal_force(xi - dt_s * xi_dot_half, T(0), r_eff, m_motion, kn, T(0)) / m_motion;
}

// The normal force that makes velocity Verlet step the pair's one-dimensional normal motion
// exactly: m (xi(t + dt) - 2 xi(t) + xi(t - dt)) / dt^2 is the force averaged over
// [t - dt, t + dt] with a triangle weight, and with it Verlet's next overlap is the exact
// one. (The plain mean over one step, [t - dt/2, t + dt/2], gives the exact impulse but not
// the exact positions: its contact times were 4.4e-4 short at dt, 1.8e-3 at 2 dt.) The
// motion is integrated by kResolvedSubsteps velocity-Verlet sub-steps over dt each way from
// the sampled overlap xi at t, through the overlap xi - dt xi_dot_half that the last step
// left: the rate at t is first Verlet's estimate, then corrected by a secant step until the
// motion backwards meets that overlap (damping makes the result depend on the rate, and
// Verlet's estimate alone biases the restitution at 3 dt). The motion
// feels the pair's own force and, held constant over the step, a_other: what the other forces
// do to the overlap (other_forces_part() at the last evaluation, extrapolated to t by
// hertz_mindlin() from the one before). Its inertia is m_motion; the damping's mass m_eff.
template <class T>
inline T resolved_normal_force(const T& xi, const T& xi_dot_half, const T& a_other, const T& r_eff,
                               const T& m_eff, const T& m_motion, const T& kn, const T& gamma_n, const T& dt_s) {
  using std::abs;
  const T inv_m = T(1) / m_motion;
  const T f_sample = hertz_normal_force(xi, xi_dot_half, r_eff, m_eff, kn, gamma_n);
  const T rate = xi_dot_half + T(0.5) * dt_s * (a_other - inv_m * f_sample);
  const auto f_sample_at = [&](const T& u) { return hertz_normal_force(xi, u, r_eff, m_eff, kn, gamma_n); };
  // free flight bounds the overlap until a first touch: a pair that cannot touch within
  // [t - dt, t + dt] feels nothing (a batch of padding lanes, or of pairs listed apart
  // that stay apart)
  const T dt2 = dt_s * dt_s;
  if (all(xi + abs(rate) * dt_s + abs(a_other) * dt2 < T(0))) return T(0);
  const T h = dt_s * T(1.0 / kResolvedSubsteps);
  const T half_h(T(0.5) * h);
  T touched = select(f_sample != T(0), T(1), T(0));
  // one velocity-Verlet sub-step of the motion from xi + d at rate v along s (time forwards,
  // sign 1, or backwards, -1): d xi/ds = v, d2 xi/ds2 = a_other - F/m
  const auto substep = [&](T& d, T& v, T& f, const T& sign) {
    const T v_half = v + half_h * (a_other - inv_m * f);
    d = d + h * v_half;
    const T f_next = hertz_normal_force(xi + d, sign * v_half, r_eff, m_eff, kn, gamma_n);
    v = v_half + half_h * (a_other - inv_m * f_next);
    touched = select(f_next != T(0), T(1), touched);
    f = f_next;
  };
  const T back = T(-1) * dt_s * xi_dot_half;  // xi(t - dt) - xi(t)
  const T forwards(1), backwards(-1);
  // the rate at t: Verlet's estimate, then a free-flight Newton step and a secant step on
  // the motion backwards, which must meet the last step's overlap; the motion forwards from
  // the same two rates, interpolated to the fitted one (the four flows run as two pairs of
  // independent chains, so that the forward flows need not wait for the fit: the law is
  // bound by the sub-steps' latency)
  const auto flow = [&](const T& u, const T& sign) {
    T d(0), v = sign * u, f = f_sample_at(u);
    for (int k = 0; k < kResolvedSubsteps; ++k) substep(d, v, f, sign);
    return d;
  };
  const T d0 = flow(rate, backwards), e0 = flow(rate, forwards);
  const T u1 = rate + (d0 - back) / dt_s;  // free flight: d(back flow)/du = -dt
  const T d1 = flow(u1, backwards), e1 = flow(u1, forwards);
  const T du = select(u1 != rate, u1 - rate, T(1));
  const T raw_slope = (d1 - d0) / du;
  const T slope = select(abs(raw_slope + dt_s) < T(0.5) * dt_s, raw_slope, T(-1) * dt_s);
  const T u2 = u1 - (d1 - back) / slope;
  const T second_difference = e1 + (u2 - u1) * select(u1 != rate, (e1 - e0) / du, dt_s) + back;
  return select(touched > T(0), m_motion * (a_other - second_difference / dt2), T(0));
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
  // The same for a pair from its squared centre distance d2_m2, its contact distance r_sum_m
  // and its relative speed squared, without a square root or a branch: the candidate test's
  // inner loop. The gap is taken as (d^2 - r^2) / (2 r), above the true one by gap^2 / (2 r),
  // a fraction gap / (2 r) of it: under 1 % within reach (a tenth of the skin).
  bool pair_takes_part(double d2_m2, double r_sum_m, double speed2_m2_s2) const {
    const double r2 = r_sum_m * r_sum_m, within = r_sum_m + reach_m, twice_gap = d2_m2 - r2;
    return (d2_m2 < r2) | ((d2_m2 < within * within) & (twice_gap * twice_gap < 4 * r2 * speed2_m2_s2 * dt_s * dt_s));
  }
};

// The tangential stiffness (Pa) a step applies. A stuck contact's tangential spring
// oscillates at w_t^2 = k_t sqrt(R xi) / m_t, with the reduced mass m_t = 2/7 m_eff of two
// solid spheres (or one on a wall) rolling against each other: 2.3 times the frequency of the
// normal spring at these k_t / k_n, so at 3 dt only ~3 steps per half period. Verlet's
// discrete oscillation runs at (2 / dt) asin(w dt / 2), fast; the resolved scheme steps the
// spring with k_t (sin(w_t dt / 2) / (w_t dt / 2))^2 instead, at which Verlet's frequency is
// w_t (the series to x^4, x = (w_t dt / 2)^2, is within 3e-6 of it at w_t dt = 2, where the
// argument is capped: beyond, Verlet's oscillation itself would be unstable). The
// multi-contact grains of a bed have other reduced masses; the correction takes the binary one.
template <Collision scheme, class T>
inline T stepped_tangential_stiffness(const T& kt, const T& poly_hertz, const T& m_eff_kg, const T& dt_s) {
  if constexpr (scheme == Collision::verlet) {
    return kt;
  } else {
    const T theta2 = kt * poly_hertz * dt_s * dt_s * T(3.5) / m_eff_kg;
    const T x = T(0.25) * select(theta2 < T(4), theta2, T(4));
    return kt * (T(1) + x * (T(-1.0 / 3) + x * (T(2.0 / 45) + x * (T(-1.0 / 315) + x * T(2.0 / 14175)))));
  }
}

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
  T poly_hertz, fn, a_other(0);
  if constexpr (scheme == Collision::verlet) {
    poly_hertz = sqrt(in.r_eff_m * in.overlap_m);
    fn = poly_hertz * (kn * in.overlap_m - in.m_eff_kg * gamma_n * g_normal);
  } else {
    const auto touching = in.overlap_m > T(0);
    poly_hertz = sqrt(in.r_eff_m * select(touching, in.overlap_m, T(0)));
    // the other forces at the last evaluation, extrapolated to this one from the one before
    // when the pair took part then: held, they lag the forces of a grain's other contacts
    // by a step (a grain falling onto one resting on the floor lost 12x Verlet's energy error
    // at dt; test_collision_scheme)
    const T m_motion = select(in.m_motion_kg > T(0), in.m_motion_kg, in.m_eff_kg);
    a_other = other_forces_part(in.overlap_m, T(-1) * g_normal, in.xi_ddot_last, in.r_eff_m, m_motion, kn, dt_s);
    const auto known = in.a_other_last == in.a_other_last;
    const T a_now = select(known, T(2) * a_other - select(known, in.a_other_last, T(0)), a_other);
    fn = resolved_normal_force(in.overlap_m, T(-1) * g_normal, a_now, in.r_eff_m, in.m_eff_kg, m_motion, kn, gamma_n,
                               dt_s);
  }

  // history: integrate, then rotate back into the tangent plane (a pair out of contact
  // has poly_hertz = 0: no tangential force, and its history is dropped below)
  if constexpr (scheme == Collision::resolved) {
    // over the part of the last step in contact: all of it, or from the onset between the
    // last sample (overlap xi + dt g.n, apart) and this one. A full step's shear at onset
    // gave stuck oblique impacts 3.4-3.7x Verlet's error at 3 dt (test_collision_scheme).
    const T xi_last = in.overlap_m + dt_s * g_normal;
    const auto began = xi_last < T(0);
    const T part = select(began, in.overlap_m / select(began, in.overlap_m - xi_last, T(1)), T(1));
    shear = shear + (dt_s * select(part > T(0), part, T(0))) * g_t;  // in (0, 1] for xi_last < 0 < xi; apart, dropped below
  } else {
    shear = shear + dt_s * g_t;
  }
  shear = shear - dot(shear, in.n) * in.n;
  const T damp_t = in.m_eff_kg * gamma_t;
  const T kt_step = stepped_tangential_stiffness<scheme>(kt, poly_hertz, in.m_eff_kg, dt_s);
  Vec3T<T> ft = T(-1) * poly_hertz * (kt_step * shear + damp_t * g_t);

  // Coulomb cap: |F_t| <= mu |F_n|; the history is rewritten so that kt s + m gamma_t g_t
  // scales with the force (LAMMPS's rescaling), which keeps the next step's force on the cone.
  const T ft_mag = sqrt(dot(ft, ft));
  const T ft_max = mu * abs(fn);
  const auto capped = ft_mag > ft_max;
  const T scale = select(capped, ft_max / select(capped, ft_mag, T(1)), T(1));
  const T damp_over_kt = select(kt_step > T(0), damp_t / select(kt_step > T(0), kt_step, T(1)), T(0));
  shear = scale * shear + ((scale - T(1)) * damp_over_kt) * g_t;
  ft = scale * ft;
  if constexpr (scheme == Collision::resolved) {
    const auto touching = in.overlap_m > T(0);
    shear = Vec3T<T>{select(touching, shear.x, T(0)), select(touching, shear.y, T(0)),
                     select(touching, shear.z, T(0))};
  }

  T excess(0), xi = in.overlap_m;
  if constexpr (scheme == Collision::resolved) {
    xi = select(in.overlap_m > T(0), in.overlap_m, T(0));
    excess = fn - poly_hertz * kn * xi;
  }
  const T elastic = poly_hertz * (T(0.4) * kn * xi * xi + T(0.5) * kt_step * dot(shear, shear));
  return {fn * in.n + ft, ft, fn, excess, a_other, elastic};
}

}  // namespace vd
