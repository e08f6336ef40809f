// Power spectrum of a sampled series at a fixed set of frequencies, streamed:
//   S(f) = |integral_0^{t_TOT} Omega(t) e^{i 2 pi f t} dt|^2 / (2 pi t_TOT)      (docs/physics.md: the observables)
// with the integral taken as the rectangle sum dt sum_{n<N} Omega_n e^{i 2 pi f n dt}, t_TOT = N dt.
// No FFT: the run cannot be stored, and a log-spaced set of frequencies is what is plotted.
//
// Frequencies: log_spaced() gives n (default 200) from f_min = 1/t_TOT_expected to the Nyquist
// frequency 1/(2 dt). The resolution of a record of length t_TOT is 1/t_TOT: below
// f ~ (n - 1) / (t_TOT ln(f_max / f_min)) the log grid is finer than that, so neighbouring
// points are correlated; above it each point is one independent periodogram value, which
// fluctuates by 100 % (chi-squared with 2 degrees of freedom): smooth over neighbouring
// points, or feed the slow component, when plotting.
//
// Phasors: z_k(n) = e^{i 2 pi a_k n}, a_k = f_k dt mod 1, follow the recurrence z <- z w_k
// (one complex multiply per frequency and sample), which drifts in phase and modulus by ~eps
// per step. Every kAnchor samples z is recomputed from the exact phase a_k n mod 1 (the
// product taken with an fma so that n up to 2^53 loses nothing), so the phasor error never
// exceeds ~kAnchor eps. The products are summed plainly within those blocks and the block
// sums compensated (Neumaier) into the total, so the sum's error is ~kAnchor eps |Omega| per
// block however long the run. Memory: 12 doubles per frequency. Cost: a complex multiply and
// add per frequency and sample, in a loop the compiler vectorises over frequencies: ~1.5 ns
// per frequency and sample, 0.3 us per sample for 200 frequencies.
#pragma once

#include "observables/flat_state.hpp"

#include <cstdint>
#include <vector>

namespace vd {

class Spectrum {
 public:
  static constexpr std::uint64_t kAnchor = 256;

  Spectrum(double sample_interval_s, std::vector<double> frequencies_hz);
  // n frequencies log-spaced from 1/t_total_expected_s to the Nyquist frequency
  static Spectrum log_spaced(double sample_interval_s, double t_total_expected_s, int n = 200);
  static std::vector<double> log_frequencies(double f_min_hz, double f_max_hz, int n);

  void add(double omega);

  const std::vector<double>& frequencies_hz() const { return f_hz_; }
  // S(f_k) at the samples so far, in (unit of Omega)^2 s
  std::vector<double> power() const;
  // the integral itself, real and imaginary parts
  void transform(std::vector<double>& re, std::vector<double>& im) const;
  std::uint64_t samples() const { return n_; }

  void save(std::vector<double>& out) const;
  void load(flat::Cursor& in);

 private:
  void anchor();

  double dt_s_;
  std::vector<double> f_hz_;
  std::vector<double> turns_;       // a_k = f_k dt mod 1
  std::vector<double> wr_, wi_;     // e^{i 2 pi a_k}
  std::vector<double> zr_, zi_;     // phasor of the next sample
  std::vector<double> br_, bi_;     // plain sum over the current block
  std::vector<double> sr_, si_, cr_, ci_;  // compensated sum of the finished blocks
  std::uint64_t n_ = 0;
};

}  // namespace vd
