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
};

template <class T>
struct ContactLawOutput {
  Vec3T<T> force;         // on i (j receives the opposite)
  Vec3T<T> tangential;    // tangential part of force, for the torques -R n x F_t
  T normal_force_n;       // signed magnitude along n (positive = repulsive)
};

// Advances the shear history `shear` (m) by one step dt_s and returns the force on i.
template <class T>
inline ContactLawOutput<T> hertz_mindlin(const ContactLawInput<T>& in, Vec3T<T>& shear,
                                         const T& dt_s, const T& kn, const T& kt,
                                         const T& gamma_n, const T& gamma_t, const T& mu) {
  using std::abs;
  using std::sqrt;
  const T g_normal = dot(in.g, in.n);
  const Vec3T<T> g_t = in.g - g_normal * in.n;
  const T poly_hertz = sqrt(in.r_eff_m * in.overlap_m);
  const T fn = poly_hertz * (kn * in.overlap_m - in.m_eff_kg * gamma_n * g_normal);

  // history: integrate, then rotate back into the tangent plane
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

  return {fn * in.n + ft, ft, fn};
}

}  // namespace vd
