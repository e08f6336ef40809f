// Measuring a two-body impact from the engine's discrete trajectory, and the converged
// reference of the same force law for a head-on impact.
#pragma once

#include <cmath>
#include <functional>

#include "kernel/engine.hpp"

namespace vd::scenarios {

// the overlap of grains 0 and 1 (slots), negative apart
inline double pair_overlap(const Engine& e) {
  const auto& g = e.grains();
  return g.radius_m[0] + g.radius_m[1] -
         std::sqrt((g.x[0] - g.x[1]) * (g.x[0] - g.x[1]) + (g.y[0] - g.y[1]) * (g.y[0] - g.y[1]) +
                   (g.z[0] - g.z[1]) * (g.z[0] - g.z[1]));
}

struct ImpactResult {
  double contact_time_s = 0;
  double max_overlap_m = 0;
  int steps_in_contact = 0;
};

// Runs the engine until the contact has ended (overlap() <= 0 after being > 0).
// Onset and end are located by linear interpolation of the overlap between the two samples
// around each crossing: exact before the onset (free flight), O(dt^2 xi'') at the end where
// xi'' -> 0. The peak is located by a parabola through the three largest samples.
inline ImpactResult run_impact(Engine& e, const std::function<double()>& overlap, int max_steps) {
  ImpactResult r;
  double prev = overlap(), prev2 = -INFINITY;
  double t_on = NAN;
  for (int k = 0; k < max_steps; ++k) {
    const double t0 = e.time_s();
    e.step();
    const double cur = overlap();
    const double dt = e.time_s() - t0;
    if (cur > 0 && prev <= 0) t_on = t0 + dt * (-prev) / (cur - prev);
    if (cur > 0) ++r.steps_in_contact;
    if (prev > 0 && prev >= cur && prev >= prev2 && std::isfinite(prev2)) {
      const double denom = prev2 - 2 * prev + cur;  // parabola through the peak samples
      const double peak = denom < 0 ? prev - 0.125 * (cur - prev2) * (cur - prev2) / denom : prev;
      r.max_overlap_m = std::max(r.max_overlap_m, peak);
    }
    if (cur <= 0 && prev > 0) {
      r.contact_time_s = t0 + dt * prev / (prev - cur) - t_on;
      return r;
    }
    prev2 = prev;
    prev = cur;
  }
  r.contact_time_s = NAN;
  return r;
}

struct ReferenceImpact {
  double restitution;
  double contact_time_s;
  double max_overlap_m;
};

// Converged head-on impact of m_eff xi'' = -sqrt(R_eff xi) (k_n xi + m_eff gamma_n xi'),
// xi(0) = 0, xi'(0) = v: classical RK4 with 2e5 steps per contact, end located by
// interpolation. Its own error (checked against Hertz theory with gamma_n = 0) is < 1e-9.
inline ReferenceImpact reference_head_on(double v, double r_eff, double m_eff, double kn,
                                         double gamma_n) {
  const auto accel = [&](double xi, double u) {
    return xi > 0 ? -std::sqrt(r_eff * xi) * (kn * xi + m_eff * gamma_n * u) / m_eff : 0.0;
  };
  const double xi_hertz = std::pow(5 * m_eff * v * v / (4 * kn * std::sqrt(r_eff)), 0.4);
  const double h = 3.0 * xi_hertz / v / 2e5;
  double xi = 0, u = v, t = 0, xi_max = 0;
  for (;;) {
    const double k1x = u, k1u = accel(xi, u);
    const double k2x = u + 0.5 * h * k1u, k2u = accel(xi + 0.5 * h * k1x, u + 0.5 * h * k1u);
    const double k3x = u + 0.5 * h * k2u, k3u = accel(xi + 0.5 * h * k2x, u + 0.5 * h * k2u);
    const double k4x = u + h * k3u, k4u = accel(xi + h * k3x, u + h * k3u);
    const double xi_new = xi + h / 6 * (k1x + 2 * k2x + 2 * k3x + k4x);
    const double u_new = u + h / 6 * (k1u + 2 * k2u + 2 * k3u + k4u);
    if (xi_new <= 0 && t > 0) {
      const double frac = xi / (xi - xi_new);
      return {-(u + frac * (u_new - u)) / v, t + frac * h, xi_max};
    }
    xi = xi_new;
    u = u_new;
    t += h;
    xi_max = std::max(xi_max, xi);
  }
}

// Hertz theory, no damping: xi_max = (5 m v^2 / (4 k_n sqrt(R)))^(2/5) and
// t_c = 2 (xi_max / v) * integral_0^1 (1 - u^(5/2))^(-1/2) du = (4/5) B(2/5, 1/2) xi_max / v.
inline double hertz_max_overlap(double v, double r_eff, double m_eff, double kn) {
  return std::pow(5 * m_eff * v * v / (4 * kn * std::sqrt(r_eff)), 0.4);
}
inline double hertz_contact_time(double v, double r_eff, double m_eff, double kn) {
  return 0.8 * std::beta(0.4, 0.5) * hertz_max_overlap(v, r_eff, m_eff, kn) / v;
}

}  // namespace vd::scenarios
