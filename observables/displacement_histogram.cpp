#include "observables/displacement_histogram.hpp"

#include "observables/flat_state.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace vd {
namespace {

using flat::next;
using flat::next_count;
using flat::next_length;

constexpr double kTag = 0x444953;  // "DIS"

void check(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("DisplacementHistogram: " + what);
}

}  // namespace

DisplacementHistogram::DisplacementHistogram(const DisplacementHistogramConfig& c) : cfg_(c) {
  check(!c.lags_samples.empty(), "lags_samples is empty");
  check(c.channels >= 1, "channels = " + std::to_string(c.channels) + ": must be >= 1");
  check(c.bins >= 4 && c.bins % 4 == 0,
        "bins = " + std::to_string(c.bins) + ": must be a positive multiple of 4");
  check(c.pilot >= 2, "pilot = " + std::to_string(c.pilot) + ": must be >= 2");
  check(c.pilot_half_width_std > 0, "pilot_half_width_std must be > 0");
  std::uint64_t t_max = 0;
  for (auto t : c.lags_samples) {
    check(t >= 1 && t <= 100000000, "lag " + std::to_string(t) + " samples: must be 1..1e8");
    t_max = std::max(t_max, t);
  }
  k_ = static_cast<std::size_t>(c.channels);
  ring_len_ = t_max + 1;
  ring_.assign(ring_len_ * k_, 0.0);
  lag_.resize(c.lags_samples.size());
  for (std::size_t i = 0; i < lag_.size(); ++i) lag_[i].t = c.lags_samples[i];
}

// One-pass central moments (Pebay 2008, eq. 2.1-2.3 with one new point): each update is exact
// in exact arithmetic, and the rounding does not accumulate as it does for raw power sums.
void DisplacementHistogram::add_moments(Moments& l, double d) {
  const double n1 = l.n;
  l.n += 1;
  const double n = l.n;
  const double delta = d - l.mean;
  const double dn = delta / n;
  const double dn2 = dn * dn;
  const double term1 = delta * dn * n1;
  l.mean += dn;
  l.m4 += term1 * dn2 * (n * n - 3 * n + 3) + 6 * dn2 * l.m2 - 4 * dn * l.m3;
  l.m3 += term1 * dn * (n - 2) - 3 * dn * l.m2;
  l.m2 += term1;
}

// The pilot's mean and std set the first range. A pilot without spread (a bed at rest)
// still needs a width: take 2^-30 of the centre's magnitude (or of 1), which the doubling
// then widens to whatever the later displacements need.
void DisplacementHistogram::fix_range(Lag& l) const {
  double mean = 0, m2 = 0;
  for (double d : l.pilot) mean += d;
  mean /= static_cast<double>(l.pilot.size());
  for (double d : l.pilot) m2 += (d - mean) * (d - mean);
  const double sd = std::sqrt(m2 / static_cast<double>(l.pilot.size()));
  l.centre = mean;
  l.half_width = cfg_.pilot_half_width_std * sd;
  if (!(l.half_width > 0)) l.half_width = std::max(std::fabs(mean), 1.0) * 0x1p-30;
  l.counts.assign(static_cast<std::size_t>(cfg_.bins), 0.0);
  l.ranged = true;
  std::vector<double> pilot;
  pilot.swap(l.pilot);
  for (double d : pilot) bin(l, d);
}

void DisplacementHistogram::bin(Lag& l, double d) const {
  const int B = cfg_.bins;
  for (;;) {
    // lo and w are recomputed from (centre, half_width), never updated incrementally
    const double lo = l.centre - l.half_width;
    const double w = 2 * l.half_width / B;
    const double k = std::floor((d - lo) / w);
    if (k >= 0 && k < B) {
      l.counts[static_cast<std::size_t>(k)] += 1;
      return;
    }
    if (!(l.half_width < 1e300)) {  // would overflow: clamp into the end bins
      l.counts[k < 0 ? 0 : B - 1] += 1;
      return;
    }
    // double the range about the same centre: old bin k becomes new bin B/4 + k/2
    std::vector<double> merged(static_cast<std::size_t>(B), 0.0);
    for (int i = 0; i < B; ++i) merged[B / 4 + i / 2] += l.counts[i];
    l.counts.swap(merged);
    l.half_width *= 2;
  }
}

void DisplacementHistogram::add(const double* v) {
  double* slot = &ring_[(n_ % ring_len_) * k_];
  for (std::size_t c = 0; c < k_; ++c) slot[c] = v[c];
  for (auto& l : lag_) {
    if (n_ < l.t) continue;
    const double* old = &ring_[((n_ - l.t) % ring_len_) * k_];
    Moments m{l.n, l.mean, l.m2, l.m3, l.m4};
    for (std::size_t c = 0; c < k_; ++c) {
      const double d = v[c] - old[c];
      if (!std::isfinite(d)) {
        ++non_finite_;
        continue;
      }
      add_moments(m, d);
      if (l.ranged) {
        bin(l, d);
      } else {
        l.pilot.push_back(d);
        if (l.pilot.size() >= static_cast<std::size_t>(cfg_.pilot)) fix_range(l);
      }
    }
    l.n = m.n, l.mean = m.mean, l.m2 = m.m2, l.m3 = m.m3, l.m4 = m.m4;
  }
  ++n_;
}

DisplacementDistribution DisplacementHistogram::result(std::size_t i) const {
  Lag l = lag_.at(i);
  DisplacementDistribution r;
  r.lag_samples = static_cast<double>(l.t);
  r.count = l.n;
  if (l.n == 0) return r;
  if (!l.ranged) fix_range(l);
  r.mean = l.mean;
  const double var = l.m2 / l.n;
  r.std = std::sqrt(var);
  if (var > 0) {
    r.skewness = (l.m3 / l.n) / (var * r.std);
    r.kurtosis = (l.m4 / l.n) / (var * var);
  }
  const int B = cfg_.bins;
  r.lo = l.centre - l.half_width;
  r.bin_width = 2 * l.half_width / B;
  r.counts = l.counts;
  r.u.resize(B);
  r.density.resize(B);
  const double s = r.std > 0 ? r.std : 1.0;
  for (int k = 0; k < B; ++k) {
    r.u[k] = (r.lo + (k + 0.5) * r.bin_width - r.mean) / s;
    r.density[k] = l.counts[k] * s / (l.n * r.bin_width);
  }
  return r;
}

void DisplacementHistogram::save(std::vector<double>& out) const {
  out.push_back(kTag);
  out.push_back(static_cast<double>(k_));
  out.push_back(cfg_.bins);
  out.push_back(cfg_.pilot);
  out.push_back(cfg_.pilot_half_width_std);
  out.push_back(static_cast<double>(lag_.size()));
  for (const auto& l : lag_) out.push_back(static_cast<double>(l.t));
  out.push_back(static_cast<double>(n_));
  out.push_back(static_cast<double>(non_finite_));
  out.insert(out.end(), ring_.begin(), ring_.end());
  for (const auto& l : lag_) {
    out.insert(out.end(), {l.n, l.mean, l.m2, l.m3, l.m4, l.ranged ? 1.0 : 0.0});
    if (l.ranged) {
      out.push_back(l.centre);
      out.push_back(l.half_width);
      out.insert(out.end(), l.counts.begin(), l.counts.end());
    } else {
      out.push_back(static_cast<double>(l.pilot.size()));
      out.insert(out.end(), l.pilot.begin(), l.pilot.end());
    }
  }
}

void DisplacementHistogram::load(flat::Cursor& in) {
  check(next(in) == kTag, "load: the saved state is not a DisplacementHistogram's");
  bool same = next(in) == static_cast<double>(k_);
  same = next(in) == cfg_.bins && same;
  same = next(in) == cfg_.pilot && same;
  same = next(in) == cfg_.pilot_half_width_std && same;
  same = next(in) == static_cast<double>(lag_.size()) && same;
  check(same, "load: saved (channels, bins, pilot, half width, number of lags) differ from "
              "this object's configuration");
  for (const auto& l : lag_)
    check(next(in) == static_cast<double>(l.t), "load: saved lags differ from this object's");
  n_ = next_count(in, "DisplacementHistogram");
  non_finite_ = next_count(in, "DisplacementHistogram");
  for (auto& x : ring_) x = next(in);
  for (auto& l : lag_) {
    l.n = next(in);
    l.mean = next(in);
    l.m2 = next(in);
    l.m3 = next(in);
    l.m4 = next(in);
    l.ranged = next(in) != 0;
    if (l.ranged) {
      l.centre = next(in);
      l.half_width = next(in);
      l.counts.resize(static_cast<std::size_t>(cfg_.bins));
      for (auto& x : l.counts) x = next(in);
      l.pilot.clear();
    } else {
      l.pilot.resize(next_length(in, "DisplacementHistogram"));
      for (auto& x : l.pilot) x = next(in);
      l.counts.clear();
    }
  }
}

}  // namespace vd
