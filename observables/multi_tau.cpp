#include "observables/multi_tau.hpp"

#include "observables/flat_state.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace vd {
namespace {

using flat::add_compensated;
using flat::next;
using flat::next_count;

constexpr double kTag = 0x4d5444;  // "MTD": catches a load() from another class's state
constexpr int kMaxLevels = 62;


void check(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("MultiTauMsd: " + what);
}

}  // namespace

MultiTauMsd::MultiTauMsd(const MultiTauConfig& c)
    : cfg_(c), p_(c.points_per_level), m_(c.averaging) {
  check(c.channels >= 1, "channels = " + std::to_string(c.channels) + ": must be >= 1");
  check(m_ >= 2, "averaging = " + std::to_string(m_) + ": must be >= 2");
  check(p_ >= m_ && p_ % m_ == 0, "points_per_level = " + std::to_string(p_) +
                                      ": must be a multiple of averaging = " + std::to_string(m_));
  check(c.max_lag_samples >= 1, "max_lag_samples must be >= 1");
  check(c.sample_interval_s > 0, "sample_interval_s must be > 0");
  // smallest L whose last lag (p - 1) m^(L-1) reaches max_lag
  levels_ = 1;
  double last_lag = p_ - 1;
  while (last_lag < static_cast<double>(c.max_lag_samples) && levels_ < kMaxLevels) {
    last_lag *= m_;
    ++levels_;
  }
  k_ = static_cast<std::size_t>(c.channels);
  k_out_ = c.per_channel ? k_ : 1;
  ring_len_ = static_cast<std::size_t>(p_) * m_;
  const auto L = static_cast<std::size_t>(levels_);
  const auto P = static_cast<std::size_t>(p_);
  ring_.assign(L * ring_len_ * k_, 0.0);
  count_.assign(L, 0);
  acc_.assign(L * k_, 0.0);
  n_acc_.assign(L, 0);
  sum_.assign(L * P * k_out_, 0.0);
  comp_.assign(L * P * k_out_, 0.0);
  pairs_.assign(L * P, 0);
  scratch_.assign(k_, 0.0);
}

void MultiTauMsd::add(const double* values) { push(0, values); }

// One value enters level k: correlate, then feed the block average of the level above.
// A loop, not recursion: scratch_ carries the value up, and is read before it is rewritten.
void MultiTauMsd::push(int k, const double* v) {
  for (;;) {
    const std::uint64_t n = count_[k];
    double* slot = &ring_[ring_index(k, n)];
    for (std::size_t c = 0; c < k_; ++c) slot[c] = v[c];
    for (int j = first_j(k); j < p_ && static_cast<std::uint64_t>(j) <= n; ++j) {
      const double* old = &ring_[ring_index(k, n - j)];
      const std::size_t s = (static_cast<std::size_t>(k) * p_ + j) * k_out_;
      if (k_out_ == 1) {
        double d2 = 0;
        for (std::size_t c = 0; c < k_; ++c) d2 += (v[c] - old[c]) * (v[c] - old[c]);
        add_compensated(sum_[s], comp_[s], d2);
      } else {
        for (std::size_t c = 0; c < k_; ++c)
          add_compensated(sum_[s + c], comp_[s + c], (v[c] - old[c]) * (v[c] - old[c]));
      }
      ++pairs_[static_cast<std::size_t>(k) * p_ + j];
    }
    count_[k] = n + 1;
    if (k + 1 >= levels_) return;  // the top level feeds nothing
    double* acc = &acc_[static_cast<std::size_t>(k) * k_];
    for (std::size_t c = 0; c < k_; ++c) acc[c] += v[c];
    if (++n_acc_[k] < static_cast<std::uint32_t>(m_)) return;
    for (std::size_t c = 0; c < k_; ++c) {
      scratch_[c] = acc[c] / m_;
      acc[c] = 0;
    }
    n_acc_[k] = 0;
    v = scratch_.data();
    ++k;
  }
}

MsdResult MultiTauMsd::result() const {
  const auto P = static_cast<std::size_t>(p_);
  // totals per (level, j): completed pairs plus the flushed partial block
  std::vector<double> tot(sum_.size()), w(pairs_.size());
  for (std::size_t i = 0; i < sum_.size(); ++i) tot[i] = sum_[i] + comp_[i];
  for (std::size_t i = 0; i < pairs_.size(); ++i) w[i] = static_cast<double>(pairs_[i]);

  std::vector<double> a(k_), b(k_);
  for (int L = 1; L < levels_; ++L) {
    const int c = static_cast<int>(n_acc_[L - 1]);  // complete level-(L-1) values pending
    if (c == 0) continue;
    const std::uint64_t n = count_[L - 1];          // they are values n - c .. n - 1
    const double weight = static_cast<double>(c) / m_;
    for (std::size_t ch = 0; ch < k_; ++ch) a[ch] = 0;
    for (int i = 0; i < c; ++i) {
      const double* x = &ring_[ring_index(L - 1, n - c + i)];
      for (std::size_t ch = 0; ch < k_; ++ch) a[ch] += x[ch];
    }
    for (std::size_t ch = 0; ch < k_; ++ch) a[ch] /= c;
    for (int j = first_j(L); j < p_; ++j) {
      const std::uint64_t back = static_cast<std::uint64_t>(j) * m_;
      if (n < back + c) break;  // the block j back was never complete
      for (std::size_t ch = 0; ch < k_; ++ch) b[ch] = 0;
      for (int i = 0; i < c; ++i) {
        const double* x = &ring_[ring_index(L - 1, n - back - c + i)];
        for (std::size_t ch = 0; ch < k_; ++ch) b[ch] += x[ch];
      }
      const std::size_t s = (static_cast<std::size_t>(L) * P + j) * k_out_;
      double d2 = 0;
      for (std::size_t ch = 0; ch < k_; ++ch) {
        const double d = a[ch] - b[ch] / c;
        if (k_out_ == 1) d2 += d * d;
        else tot[s + ch] += weight * d * d;
      }
      if (k_out_ == 1) tot[s] += weight * d2;
      w[static_cast<std::size_t>(L) * P + j] += weight;
    }
  }

  MsdResult r;
  for (int L = 0; L < levels_; ++L) {
    const double block = std::pow(static_cast<double>(m_), L);
    for (int j = first_j(L); j < p_; ++j) {
      const std::size_t lj = static_cast<std::size_t>(L) * P + j;
      if (w[lj] == 0) continue;
      r.lag_samples.push_back(j * block);
      r.lag_s.push_back(j * block * cfg_.sample_interval_s);
      r.pairs.push_back(w[lj]);
      const double* t = &tot[lj * k_out_];
      double all = 0;
      for (std::size_t ch = 0; ch < k_out_; ++ch) {
        all += t[ch];
        if (cfg_.per_channel) r.msd_per_channel.push_back(t[ch] / w[lj]);
      }
      r.msd.push_back(all / (w[lj] * static_cast<double>(k_)));
    }
  }
  return r;
}

void MultiTauMsd::save(std::vector<double>& out) const {
  out.push_back(kTag);
  out.push_back(static_cast<double>(k_));
  out.push_back(p_);
  out.push_back(m_);
  out.push_back(levels_);
  out.push_back(static_cast<double>(k_out_));
  out.insert(out.end(), ring_.begin(), ring_.end());
  for (auto n : count_) out.push_back(static_cast<double>(n));
  out.insert(out.end(), acc_.begin(), acc_.end());
  for (auto n : n_acc_) out.push_back(n);
  out.insert(out.end(), sum_.begin(), sum_.end());
  out.insert(out.end(), comp_.begin(), comp_.end());
  for (auto n : pairs_) out.push_back(static_cast<double>(n));
}

void MultiTauMsd::load(flat::Cursor& in) {
  check(next(in) == kTag, "load: the saved state is not a MultiTauMsd's");
  const double k = next(in), p = next(in), m = next(in), L = next(in), ko = next(in);
  check(k == static_cast<double>(k_) && p == p_ && m == m_ && L == levels_ &&
            ko == static_cast<double>(k_out_),
        "load: saved (channels, p, m, levels, per_channel) = (" + std::to_string(k) + ", " +
            std::to_string(p) + ", " + std::to_string(m) + ", " + std::to_string(L) + ", " +
            std::to_string(ko != 1) + ") differ from this object's configuration");
  for (auto& x : ring_) x = next(in);
  for (auto& n : count_) n = next_count(in, "MultiTauMsd");
  for (auto& x : acc_) x = next(in);
  for (auto& n : n_acc_) n = static_cast<std::uint32_t>(next_count(in, "MultiTauMsd"));
  for (auto& x : sum_) x = next(in);
  for (auto& x : comp_) x = next(in);
  for (auto& n : pairs_) n = next_count(in, "MultiTauMsd");
}

}  // namespace vd
