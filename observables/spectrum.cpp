#include "observables/spectrum.hpp"

#include "observables/flat_state.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace vd {
namespace {

using flat::add_compensated;
using flat::next;

constexpr double kTag = 0x535043;  // "SPC"

// n a mod 1 in [-1/2, 1/2), to ~eps: hi + lo = n a exactly (fma), hi - floor(hi) is exact.
double phase_turns(std::uint64_t n, double a) {
  const double nd = static_cast<double>(n);
  const double hi = nd * a;
  const double lo = std::fma(nd, a, -hi);
  double t = (hi - std::floor(hi)) + lo;
  t -= std::floor(t + 0.5);
  return t;
}

}  // namespace

Spectrum::Spectrum(double sample_interval_s, std::vector<double> frequencies_hz)
    : dt_s_(sample_interval_s), f_hz_(std::move(frequencies_hz)) {
  if (!(dt_s_ > 0))
    throw std::invalid_argument("Spectrum: sample_interval_s = " + std::to_string(dt_s_) +
                                ": must be > 0");
  const std::size_t n = f_hz_.size();
  turns_.resize(n);
  wr_.resize(n);
  wi_.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    if (!(f_hz_[k] >= 0))
      throw std::invalid_argument("Spectrum: frequency " + std::to_string(f_hz_[k]) +
                                  " Hz: must be >= 0");
    const double a = f_hz_[k] * dt_s_;
    turns_[k] = a - std::floor(a);
    const double phi = 2 * std::numbers::pi * phase_turns(1, turns_[k]);
    wr_[k] = std::cos(phi);
    wi_[k] = std::sin(phi);
  }
  zr_.assign(n, 1.0);
  zi_.assign(n, 0.0);
  br_.assign(n, 0.0);
  bi_.assign(n, 0.0);
  sr_.assign(n, 0.0);
  si_.assign(n, 0.0);
  cr_.assign(n, 0.0);
  ci_.assign(n, 0.0);
}

std::vector<double> Spectrum::log_frequencies(double f_min_hz, double f_max_hz, int n) {
  if (!(f_min_hz > 0 && f_max_hz > f_min_hz) || n < 2)
    throw std::invalid_argument("Spectrum::log_frequencies: need 0 < f_min < f_max and n >= 2, "
                                "got f_min = " + std::to_string(f_min_hz) + " Hz, f_max = " +
                                std::to_string(f_max_hz) + " Hz, n = " + std::to_string(n));
  std::vector<double> f(n);
  const double r = std::log(f_max_hz / f_min_hz) / (n - 1);
  for (int i = 0; i < n; ++i) f[i] = f_min_hz * std::exp(r * i);
  f[n - 1] = f_max_hz;
  return f;
}

Spectrum Spectrum::log_spaced(double sample_interval_s, double t_total_expected_s, int n) {
  return Spectrum(sample_interval_s,
                  log_frequencies(1.0 / t_total_expected_s, 0.5 / sample_interval_s, n));
}

void Spectrum::add(double omega) {
  const std::size_t nf = f_hz_.size();
  double* __restrict zr = zr_.data();
  double* __restrict zi = zi_.data();
  double* __restrict br = br_.data();
  double* __restrict bi = bi_.data();
  const double* __restrict wr = wr_.data();
  const double* __restrict wi = wi_.data();
  for (std::size_t k = 0; k < nf; ++k) {
    br[k] += omega * zr[k];
    bi[k] += omega * zi[k];
    const double r = zr[k] * wr[k] - zi[k] * wi[k];
    zi[k] = zr[k] * wi[k] + zi[k] * wr[k];
    zr[k] = r;
  }
  if (++n_ % kAnchor == 0) anchor();
}

// close the block: fold its sum into the compensated total, restart the phasors exactly
void Spectrum::anchor() {
  for (std::size_t k = 0; k < f_hz_.size(); ++k) {
    add_compensated(sr_[k], cr_[k], br_[k]);
    add_compensated(si_[k], ci_[k], bi_[k]);
    br_[k] = bi_[k] = 0;
    const double phi = 2 * std::numbers::pi * phase_turns(n_, turns_[k]);
    zr_[k] = std::cos(phi);
    zi_[k] = std::sin(phi);
  }
}

void Spectrum::transform(std::vector<double>& re, std::vector<double>& im) const {
  const std::size_t nf = f_hz_.size();
  re.resize(nf);
  im.resize(nf);
  for (std::size_t k = 0; k < nf; ++k) {
    re[k] = dt_s_ * ((sr_[k] + cr_[k]) + br_[k]);
    im[k] = dt_s_ * ((si_[k] + ci_[k]) + bi_[k]);
  }
}

std::vector<double> Spectrum::power() const {
  std::vector<double> re, im, s(f_hz_.size(), 0.0);
  if (n_ == 0) return s;
  transform(re, im);
  const double t_total = static_cast<double>(n_) * dt_s_;
  for (std::size_t k = 0; k < s.size(); ++k)
    s[k] = (re[k] * re[k] + im[k] * im[k]) / (2 * std::numbers::pi * t_total);
  return s;
}

void Spectrum::save(std::vector<double>& out) const {
  out.push_back(kTag);
  out.push_back(static_cast<double>(f_hz_.size()));
  out.push_back(dt_s_);
  out.insert(out.end(), f_hz_.begin(), f_hz_.end());
  out.push_back(static_cast<double>(n_));
  for (const auto* v : {&zr_, &zi_, &br_, &bi_, &sr_, &si_, &cr_, &ci_})
    out.insert(out.end(), v->begin(), v->end());
}

void Spectrum::load(flat::Cursor& in) {
  if (next(in) != kTag)
    throw std::invalid_argument("Spectrum::load: the saved state is not a Spectrum's");
  const double nf = next(in), dt = next(in);
  bool same = nf == static_cast<double>(f_hz_.size()) && dt == dt_s_;
  for (std::size_t k = 0; same && k < f_hz_.size(); ++k) same = next(in) == f_hz_[k];
  if (!same)
    throw std::invalid_argument("Spectrum::load: saved frequencies or sample interval differ "
                                "from this object's");
  const double n = next(in);
  if (!(n >= 0 && n < 9007199254740992.0 && n == std::floor(n)))
    throw std::invalid_argument("Spectrum::load: corrupt sample count in saved state");
  n_ = static_cast<std::uint64_t>(n);
  for (auto* v : {&zr_, &zi_, &br_, &bi_, &sr_, &si_, &cr_, &ci_})
    for (auto& x : *v) x = next(in);
}

}  // namespace vd
