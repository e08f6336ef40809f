#include "observables/slow_component.hpp"

#include "observables/flat_state.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace vd {
namespace {

using flat::add_compensated;
using flat::next;

constexpr double kTag = 0x534c57;  // "SLW"

}  // namespace

SlowComponent::SlowComponent(double sample_interval_s, double tau_s) : dt_s_(sample_interval_s) {
  if (!(sample_interval_s > 0) || !(tau_s > 0))
    throw std::invalid_argument("SlowComponent: sample_interval_s = " +
                                std::to_string(sample_interval_s) + ", tau_s = " +
                                std::to_string(tau_s) + ": both must be > 0");
  const double w = std::round(tau_s / sample_interval_s);
  if (w < 1 || w > 1e9)
    throw std::invalid_argument("SlowComponent: tau_s / sample_interval_s = " +
                                std::to_string(tau_s / sample_interval_s) +
                                ": the window must hold 1 to 1e9 samples");
  w_ = static_cast<std::uint64_t>(w);
  ring_.assign(w_ + 1, 0.0);
}

std::optional<SlowComponent::Sample> SlowComponent::add(double omega) {
  const std::uint64_t i = n_in_;
  const std::uint64_t len = w_ + 1;
  ring_[i % len] = omega;
  std::optional<Sample> out;
  if (i >= w_) {
    // window n = i - W: half weights at both ends (trapezoid), inner_ holds the W - 1 between
    const std::uint64_t n = i - w_;
    const double omega_s = (0.5 * ring_[n % len] + (inner_ + inner_comp_) + 0.5 * omega) /
                           static_cast<double>(w_);
    if (n > 0) add_compensated(theta_s_, theta_comp_, 0.5 * dt_s_ * (last_omega_s_ + omega_s));
    last_omega_s_ = omega_s;
    out = Sample{n, omega_s, theta_s()};
  }
  // slide the interior to samples i - W + 2 .. i for the next window
  if (i >= 1) add_compensated(inner_, inner_comp_, omega);
  if (i >= w_) add_compensated(inner_, inner_comp_, -ring_[(i - w_ + 1) % len]);
  n_in_ = i + 1;
  if (n_in_ % w_ == 0) {
    // re-sum from the ring: the running sum's error restarts from that of one summation
    inner_ = inner_comp_ = 0;
    const std::uint64_t first = i + 2 > w_ ? std::max<std::uint64_t>(1, i + 2 - w_) : 1;
    for (std::uint64_t k = first; k <= i; ++k) add_compensated(inner_, inner_comp_, ring_[k % len]);
  }
  return out;
}

void SlowComponent::save(std::vector<double>& out) const {
  out.push_back(kTag);
  out.push_back(static_cast<double>(w_));
  out.push_back(static_cast<double>(n_in_));
  out.insert(out.end(), ring_.begin(), ring_.end());
  out.push_back(inner_);
  out.push_back(inner_comp_);
  out.push_back(last_omega_s_);
  out.push_back(theta_s_);
  out.push_back(theta_comp_);
}

void SlowComponent::load(flat::Cursor& in) {
  if (next(in) != kTag)
    throw std::invalid_argument("SlowComponent::load: the saved state is not a SlowComponent's");
  const double w = next(in);
  if (w != static_cast<double>(w_))
    throw std::invalid_argument("SlowComponent::load: saved window W = " + std::to_string(w) +
                                " samples differs from this object's " + std::to_string(w_));
  const double n = next(in);
  if (!(n >= 0 && n < 9007199254740992.0 && n == std::floor(n)))
    throw std::invalid_argument("SlowComponent::load: corrupt sample count in saved state");
  n_in_ = static_cast<std::uint64_t>(n);
  for (auto& x : ring_) x = next(in);
  inner_ = next(in);
  inner_comp_ = next(in);
  last_omega_s_ = next(in);
  theta_s_ = next(in);
  theta_comp_ = next(in);
}

}  // namespace vd
