// Whole-run moments, streamed: the variance <w^2> - <w>^2 of the probe's angular velocity and
// the covariance C(x, y) = 1 - <(x' - y')^2> / (<x'^2> + <y'^2>), x' = x - <x>, of Theta_c and
// theta (docs/physics.md: the observables). Averages are plain time averages over the N samples (1/N).
//
// Welford's updates of the mean and the centred co-moments, not sums of x, x^2, x y: theta and
// Theta_c are random walks whose mean is far from zero, and <x^2> - <x>^2 from raw sums
// cancels almost every digit. The data are also shifted by their first value: Welford's
// mean update rounds by eps |mean| per step, which over 1e8 steps of a series sitting at
// 1e6 (in units of its spread 1) random-walks to ~1e-6; shifted, the mean is of the order of
// the spread and the error of the order of eps sqrt(N) spread. Written out,
// C = 2 <x'y'> / (<x'^2> + <y'^2>) (as the paper notes), which coefficient() evaluates.
#pragma once

#include "observables/flat_state.hpp"

#include <cstdint>
#include <vector>

namespace vd {

class RunningVariance {
 public:
  void add(double x);
  std::uint64_t count() const { return n_; }
  double mean() const { return shift_ + mean_; }
  double variance() const { return n_ ? m2_ / static_cast<double>(n_) : 0.0; }  // 1/N

  void save(std::vector<double>& out) const;
  void load(flat::Cursor& in);

 private:
  std::uint64_t n_ = 0;
  double shift_ = 0;  // the first sample
  double mean_ = 0, m2_ = 0;  // of the shifted samples
};

class Covariance {
 public:
  void add(double x, double y);
  std::uint64_t count() const { return n_; }
  double mean_x() const { return shift_x_ + mean_x_; }
  double mean_y() const { return shift_y_ + mean_y_; }
  double var_x() const { return per_n(m2x_); }   // <x'^2>
  double var_y() const { return per_n(m2y_); }   // <y'^2>
  double cov_xy() const { return per_n(cxy_); }  // <x'y'>
  // C(x, y); 0 when both series are constant
  double coefficient() const;

  void save(std::vector<double>& out) const;
  void load(flat::Cursor& in);

 private:
  double per_n(double s) const { return n_ ? s / static_cast<double>(n_) : 0.0; }
  std::uint64_t n_ = 0;
  double shift_x_ = 0, shift_y_ = 0;  // the first sample
  double mean_x_ = 0, mean_y_ = 0, m2x_ = 0, m2y_ = 0, cxy_ = 0;  // of the shifted samples
};

}  // namespace vd
