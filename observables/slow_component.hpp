// The slow component of a sampled angular velocity, streamed:
//   Omega_s(t) = (1/tau) integral_t^{t+tau} Omega_c dt',   Theta_s(t) = integral_0^t Omega_s dt'
// (docs/physics.md: the observables; tau = 1.35 s for Omega_c, 2 s for the probe).
//
// Integration rule: the trapezoid, as for Theta_c (observables/angles.hpp), so that with
// W = tau / dt samples in the window
//   Omega_s[n] = (1/W) (Omega[n]/2 + Omega[n+1] + ... + Omega[n+W-1] + Omega[n+W]/2)
//              = (Theta_c[n+W] - Theta_c[n]) / tau     exactly, in exact arithmetic,
// and Theta_s[n] = sum of dt (Omega_s[i-1] + Omega_s[i]) / 2 from Theta_s[0] = 0.
// Omega_s[n] belongs to the time t_n of the window's start, so it is known only W samples
// later: add() of sample n + W returns Omega_s[n].
//
// The window sum runs over 1e8 samples: a plain running sum (add the new, subtract the old)
// drifts by ~eps per step, a random walk of rounding that is never forgotten. We keep it
// compensated (Neumaier) and also re-sum the ring from scratch every W samples, so the error
// of the sum never exceeds that of summing W numbers once. The re-summation costs O(1) per
// sample amortised and is scheduled by the sample count, which is part of the saved state,
// so a resumed run reproduces it bit for bit.
//
// Memory: the ring of W + 1 samples (W = 1e5 for tau = 1.35 s sampled every 1.35e-5 s:
// 0.8 MB; sample every few steps to shrink it).
#pragma once

#include "observables/flat_state.hpp"

#include <cstdint>
#include <optional>
#include <vector>

namespace vd {

class SlowComponent {
 public:
  // tau_s is rounded to a whole number W >= 1 of sample intervals: tau() returns W dt_s
  SlowComponent(double sample_interval_s, double tau_s = 1.35);

  struct Sample {
    std::uint64_t index;  // n: Omega_s over [t_n, t_n + tau], t_n = n dt
    double omega_s;       // rad/s
    double theta_s;       // rad, Theta_s(t_n), 0 at n = 0
  };
  // Feed Omega[i]; returns Omega_s[i - W] once i >= W.
  std::optional<Sample> add(double omega);

  std::uint64_t window_samples() const { return w_; }
  double tau_s() const { return static_cast<double>(w_) * dt_s_; }
  std::uint64_t samples_in() const { return n_in_; }
  double theta_s() const { return theta_s_ + theta_comp_; }  // at the last output

  void save(std::vector<double>& out) const;
  void load(flat::Cursor& in);

 private:
  double dt_s_;
  std::uint64_t w_;
  std::vector<double> ring_;   // the last W + 1 samples, sample i at i % (W + 1)
  std::uint64_t n_in_ = 0;
  double inner_ = 0, inner_comp_ = 0;  // sum of the W - 1 interior samples of the window
  double last_omega_s_ = 0;
  double theta_s_ = 0, theta_comp_ = 0;
};

}  // namespace vd
