// Mean-squared displacement over log-spaced lags, streamed: the multiple-tau correlator of
// Ramirez, Sukumaran, Vorselaars and Likhtman, J. Chem. Phys. 133, 154103 (2010).
//
// Level k holds values block-averaged over b_k = m^k samples; it correlates each new value
// with those j = 1..p-1 (level 0) or j = p/m..p-1 (levels k > 0) values back, i.e. lags
// j b_k, so the lags run 1..p-1, then p..2(p-1) step 2, ... up to (p-1) m^(L-1) samples, with
// no lag counted twice. m values of level k average into one of level k+1.
//
// The design choice: the squared difference (X_k(n) - X_k(n-j))^2 of the level's averaged
// values is accumulated directly, not the correlator <x(t+T) x(t)> of Ramirez et al. with
// msd = <x^2>_late - 2 <x x> + <x^2>_early. Our series (theta, Theta_c, theta_i) are
// unbounded random walks: x^2 grows like t_TOT while the msd at short lags is tiny, so the
// product form cancels terms ~1e4 rad^2 to leave ~1e-10 rad^2 and keeps no digits; it also
// needs the two <x^2> averaged over exactly the pairs that entered <x x> at each lag. The
// difference form loses nothing and has no such bookkeeping.
//
// What block averaging does to the estimate: at level k the pair measures the squared mean
// of b = b_k displacements at lag T = j b whose start points are consecutive. A ballistic
// series (x = x0 + v t) gives exactly (v T)^2. For a random walk of unit step variance the
// displacements share T - |i - i'| steps, so the expected value is T - (b - 1/b)/3: a
// relative bias -(b^2 - 1)/(3 b T) <= -1/(3 j), at most 1/(3 p/m) = 4 % for the defaults
// (p = 16, m = 2), and zero at level 0. A mean drift adds no bias (its cross term with the
// noise averages out). The tests check the ballistic and random-walk cases against these
// numbers, and every level of all three against the estimator written out.
//
// The end of the run: the last samples that do not fill a level-L block would be lost to the
// lags of level L. result() flushes the partly filled block of each level L >= 1: it holds
// c < m complete level-(L-1) values, which it pairs with the c values at the same position
// inside the level-L block j back (the level-(L-1) ring keeps p m values for this), as one pair
// of weight c/m (the share of start points it covers). This is the same estimator with a
// shorter block, exact for a ballistic series. Samples still in the partial blocks of lower
// levels are not recovered at level L: at most b_{L-1} - 1 end points (recovering them would
// need rings that grow with L). result() is const: it does not change the state, so it can
// be called mid-run and the run continued, or saved and resumed, unchanged.
//
// Memory: L levels x (p m ring + 1 accumulator) x K channels + L p sums (x K if per-channel
// results are kept); L = 1 + ceil(log_m(max_lag / (p - 1))) is fixed at construction, so the
// state does not grow with the number of samples. Cost per sample: about 1.5 p K squared
// differences for m = 2 (p - 1 at level 0, p/2 over all the higher levels together), each
// compensated-summed: ~90 ns for K = 1, ~0.6 ns per channel and pair for K in the thousands.
#pragma once

#include "observables/flat_state.hpp"

#include <cstdint>
#include <vector>

namespace vd {

struct MultiTauConfig {
  int channels = 1;                       // K values per sample, msd averaged over them
  int points_per_level = 16;              // p (Ramirez et al.: p = 16)
  int averaging = 2;                      // m; p must be a multiple of m
  std::uint64_t max_lag_samples = 1 << 20;  // longest lag wanted, e.g. the run length
  double sample_interval_s = 1.0;         // time between samples, for lag_s
  bool per_channel = false;               // also keep each channel's msd (K ~ 100 grains)
};

struct MsdResult {
  std::vector<double> lag_samples;  // lag in samples (integer-valued)
  std::vector<double> lag_s;        // lag_samples * sample_interval_s
  std::vector<double> msd;          // averaged over channels
  std::vector<double> pairs;        // number of pairs at that lag (flushed pairs weigh c/m)
  // per_channel only: msd of channel c at lag i is msd_per_channel[i * channels + c]
  std::vector<double> msd_per_channel;
};

class MultiTauMsd {
 public:
  explicit MultiTauMsd(const MultiTauConfig& config);

  // one sample: config.channels values
  void add(const double* values);
  void add(double value) { add(&value); }  // one-channel convenience

  // Lags with at least one pair, ascending, partial blocks flushed (see the top).
  MsdResult result() const;

  std::uint64_t samples() const { return count_.empty() ? 0 : count_[0]; }
  int levels() const { return levels_; }
  const MultiTauConfig& config() const { return cfg_; }

  // Exact state as flat doubles; load() into an object built with the same config.
  void save(std::vector<double>& out) const;
  void load(flat::Cursor& in);

 private:
  void push(int level, const double* v);
  std::size_t ring_index(int level, std::uint64_t n) const {
    return (static_cast<std::size_t>(level) * ring_len_ + n % ring_len_) * k_;
  }
  int first_j(int level) const { return level == 0 ? 1 : p_ / m_; }

  MultiTauConfig cfg_;
  int p_, m_, levels_;
  std::size_t k_, k_out_, ring_len_;
  std::vector<double> ring_;             // [level][ring_len][K]
  std::vector<std::uint64_t> count_;     // values entered per level
  std::vector<double> acc_;              // [level][K] sum toward the next level's value
  std::vector<std::uint32_t> n_acc_;     // values in acc_ per level
  std::vector<double> sum_, comp_;       // [level][p][K_out] Neumaier sum of squared differences
  std::vector<std::uint64_t> pairs_;     // [level][p]
  std::vector<double> scratch_;          // K, the value handed to the next level
};

}  // namespace vd
