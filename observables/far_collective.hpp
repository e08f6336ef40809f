// The collective rotation of the grains outside the probe's reach, a diagnostic beside the
// paper's Omega_c (observables/angles.hpp):
//   Omega_far(t) = mean of thetadot_i over the grains whose centres are outside the reach at t,
//   Theta_far = integral_0^t Omega_far dt' (trapezoid, compensated, as Theta_c).
// The reach is the blade's swept cylinder grown by one grain diameter on every side, in the
// lab frame (the blade does not vibrate): r < r_max and z_lo < z < z_hi. A grain in it touches
// the blade or a grain that does. Omega_c weights thetadot_i = v_phi / r, so the few grains
// near the axis, which only the blade stirs, can dominate it; Omega_far asks whether the bed
// away from the blade turns too. The set of grains averaged changes from sample to sample, so
// Omega_far has small jumps when grains cross the reach's surface; the count is reported.
#pragma once

#include <cstdint>
#include <vector>

#include "observables/flat_state.hpp"
#include "kernel/grains.hpp"

namespace vd {

struct ProbeReach {
  double r_max_m = 0;           // 0: no reach (no probe)
  double z_lo_m = 0, z_hi_m = 0;
  bool contains(double x, double y, double z) const {
    return x * x + y * y < r_max_m * r_max_m && z > z_lo_m && z < z_hi_m;
  }
};

class FarCollective {
 public:
  explicit FarCollective(const ProbeReach& reach) : reach_(reach) {}

  // thetadot_by_id from GrainAngles at the same sample
  void sample(const GrainState& grains, const std::vector<double>& thetadot_by_id, double t_s);

  double omega_far() const { return omega_; }                  // rad/s
  double theta_far() const { return theta_ + theta_comp_; }    // rad
  double grains_in_reach() const { return in_reach_; }
  std::uint64_t samples() const { return samples_; }
  double time_s() const { return t_last_s_; }                  // of the last sample

  void save(std::vector<double>& out) const;
  void load(flat::Cursor& in);

 private:
  ProbeReach reach_;
  double omega_ = 0, theta_ = 0, theta_comp_ = 0, t_last_s_ = 0, in_reach_ = 0;
  std::uint64_t samples_ = 0;
};

}  // namespace vd
