// Azimuthal angles of the grains about the container's axis (the z axis), per grain and
// collective (docs/physics.md: the observables):
//   theta_i = atan2(y_i, x_i) unwrapped in time,   thetadot_i = (r_i x v_i)_z / (x_i^2 + y_i^2),
//   Omega_c = (1/N) sum_i thetadot_i,              Theta_c = integral_0^t Omega_c dt'.
//
// Unwrapping: between two samples a grain is assumed to turn by less than pi about the axis,
// so the increment is the atan2 difference wrapped into (-pi, pi]. A grain moving at v at
// radius r turns v dt / r per sample interval dt: the assumption holds except within
// r < v dt / pi of the axis, where the azimuth is ill-defined anyway and a pass through the
// axis is a genuine jump of ~pi. theta_i is kept as atan2 + 2 pi (whole turns), not summed
// increment by increment, so it carries one rounding however many turns it has made.
//
// The r -> 0 guard: thetadot_i = (r x v)_z / max(x^2 + y^2, r_min^2). Exact for r >= r_min,
// continuous at r_min, bounded by |v| / r_min inside, and zero on the axis. No grain is
// dropped from the average, so N is fixed and Omega_c has no jumps when a grain crosses
// r_min (a jump would be broadband noise in the spectrum). r_min of one grain radius (2 mm)
// touches only the few grains straddling the axis.
//
// Theta_c integrates Omega_c with the trapezoid rule between samples (second order, the rule
// the slow component uses too: observables/slow_component.hpp), compensated (Neumaier)
// because it is a sum of ~1e8 terms.
//
// Per-grain state is indexed by permanent id, never by slot (slots change at every Morton
// re-sort), and the collective sum runs in id order, so Omega_c does not depend on the
// memory order of the grains, bit for bit. Memory: 4 doubles per grain, all saved, so that
// even the output read right after a resume is bit-identical.
#pragma once

#include <cstdint>
#include <vector>

#include "observables/flat_state.hpp"
#include "kernel/grains.hpp"

namespace vd {

class GrainAngles {
 public:
  explicit GrainAngles(double r_min_m = 2e-3);

  // Read the grains at time t_s (increasing). The first call fixes the grain set, sets
  // Theta_c = 0 and theta_i = atan2(y_i, x_i) in (-pi, pi].
  void sample(const GrainState& grains, double t_s);

  std::size_t grains() const { return a_.size(); }
  std::uint64_t samples() const { return samples_; }
  double time_s() const { return t_last_s_; }
  double omega_c() const { return omega_c_; }                         // rad/s
  double theta_c() const { return theta_c_ + theta_c_comp_; }         // rad
  // by permanent id, at the last sample
  const std::vector<double>& theta_by_id() const { return theta_; }   // rad
  const std::vector<double>& thetadot_by_id() const { return thetadot_; }  // rad/s

  // the guarded angular velocity of one grain, for anyone who needs the same rule
  static double thetadot(double x, double y, double vx, double vy, double r_min_m) {
    const double r2 = x * x + y * y;
    const double floor2 = r_min_m * r_min_m;
    return (x * vy - y * vx) / (r2 > floor2 ? r2 : floor2);
  }

  void save(std::vector<double>& out) const;
  void load(flat::Cursor& in);

 private:
  double r_min_m_;
  std::vector<double> a_;        // last atan2, per id
  std::vector<double> turns_;    // whole turns, integer-valued, per id
  std::vector<double> theta_;    // a_ + 2 pi turns_, per id
  std::vector<double> thetadot_; // per id
  double omega_c_ = 0;
  double theta_c_ = 0, theta_c_comp_ = 0;
  double t_last_s_ = 0;
  std::uint64_t samples_ = 0;
};

}  // namespace vd
