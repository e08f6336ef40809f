// MultiTauMsd against brute-force averages over series short enough to store.
//
// Two references: the direct msd (1/(N-T)) sum_t (x(t+T) - x(t))^2, which the first level
// must reproduce to rounding; and the block-averaged estimator written out from the stored
// series (aligned blocks of b = m^k samples, all pairs j blocks apart, plus the flushed partial
// block), which every level must reproduce to rounding. What separates the two at the higher
// levels is the smoothing of block averaging, checked against its expected value.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "observables/multi_tau.hpp"

#include "tests/observer_test_util.hpp"

namespace vd {
namespace {

std::vector<double> random_walk(std::size_t n, unsigned seed, double drift = 0.0) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> step(0.0, 1.0);
  std::vector<double> x(n);
  double s = 0;
  for (std::size_t i = 0; i < n; ++i) {
    x[i] = s;
    s += step(rng) + drift;
  }
  return x;
}

double direct_msd(const std::vector<double>& x, std::size_t lag) {
  long double s = 0;
  for (std::size_t t = 0; t + lag < x.size(); ++t) {
    const long double d = static_cast<long double>(x[t + lag]) - x[t];
    s += d * d;
  }
  return static_cast<double>(s / static_cast<long double>(x.size() - lag));
}

long double block_mean(const std::vector<double>& x, std::size_t first, std::size_t len) {
  long double s = 0;
  for (std::size_t i = first; i < first + len; ++i) s += x[i];
  return s / static_cast<long double>(len);
}

// The multi-tau estimator at lag j m^L written out: aligned blocks of b = m^L samples j
// apart, and the partial block of c complete sub-blocks of m^(L-1) weighing c/m.
void block_estimator(const std::vector<double>& x, int m, int L, int j, double& msd,
                     double& pairs) {
  const std::size_t b = static_cast<std::size_t>(std::pow(m, L));
  const std::size_t blocks = x.size() / b;
  long double s = 0, w = 0;
  for (std::size_t n = j; n < blocks; ++n) {
    const long double d = block_mean(x, n * b, b) - block_mean(x, (n - j) * b, b);
    s += d * d;
    w += 1;
  }
  if (L >= 1) {
    const std::size_t sub = b / m;
    const std::size_t c = (x.size() - blocks * b) / sub;
    if (c > 0 && blocks >= static_cast<std::size_t>(j)) {
      const std::size_t start = blocks * b, len = c * sub;
      const long double d = block_mean(x, start, len) - block_mean(x, start - j * b, len);
      const long double weight = static_cast<long double>(c) / m;
      s += weight * d * d;
      w += weight;
    }
  }
  msd = w > 0 ? static_cast<double>(s / w) : 0.0;
  pairs = static_cast<double>(w);
}

MultiTauMsd run(const std::vector<double>& x, std::uint64_t max_lag) {
  MultiTauConfig c;
  c.max_lag_samples = max_lag;
  MultiTauMsd mt(c);
  for (double v : x) mt.add(v);
  return mt;
}

TEST(MultiTauMsd, LagsAreLogSpacedWithoutRepeats) {
  MultiTauConfig c;
  c.max_lag_samples = 1000;
  MultiTauMsd mt(c);
  for (int i = 0; i < 5000; ++i) mt.add(0.5 * i);
  const MsdResult r = mt.result();
  // 1..15, then 16..30 step 2, 32..60 step 4, ...
  ASSERT_GE(r.lag_samples.size(), 23u);
  for (int i = 0; i < 15; ++i) EXPECT_EQ(r.lag_samples[i], i + 1);
  for (int i = 0; i < 8; ++i) EXPECT_EQ(r.lag_samples[15 + i], 16 + 2 * i);
  for (std::size_t i = 1; i < r.lag_samples.size(); ++i)
    EXPECT_GT(r.lag_samples[i], r.lag_samples[i - 1]);
  EXPECT_GE(r.lag_samples.back(), 1000);
  EXPECT_EQ(mt.levels(), 8);  // 15 * 2^6 = 960 < 1000 <= 15 * 2^7
}

// Level 0 averages nothing: it is the direct msd, to rounding, with N - T pairs.
TEST(MultiTauMsd, FirstLevelIsExact) {
  const auto x = random_walk(5000, 1);
  const MsdResult r = run(x, 5000).result();
  double worst = 0;
  for (std::size_t i = 0; i < 15; ++i) {
    const auto lag = static_cast<std::size_t>(r.lag_samples[i]);
    worst = std::max(worst, std::fabs(r.msd[i] / direct_msd(x, lag) - 1));
    EXPECT_EQ(r.pairs[i], static_cast<double>(x.size() - lag));
  }
  RecordProperty("level0_worst_relative_error", sci(worst));
  EXPECT_LT(worst, 1e-12);
}

// Every lag of every level is the block estimator, flushed partial blocks included, on a
// random walk, a ballistic series and their mix; N is odd so that partial blocks exist.
TEST(MultiTauMsd, EveryLevelIsTheBlockEstimator) {
  const std::size_t n = 6007;
  std::vector<std::vector<double>> series;
  series.push_back(random_walk(n, 2));
  series.push_back(random_walk(n, 3, 0.7));  // mix: drift + noise
  std::vector<double> ballistic(n);
  for (std::size_t i = 0; i < n; ++i) ballistic[i] = 3.0 + 0.25 * static_cast<double>(i);
  series.push_back(ballistic);
  for (const auto& x : series) {
    const MultiTauMsd mt = run(x, n);
    const MsdResult r = mt.result();
    double worst = 0;
    std::size_t i = 0, flushed = 0;
    for (int L = 0; L < mt.levels(); ++L)
      for (int j = L == 0 ? 1 : 8; j < 16; ++j) {
        double ref, pairs;
        block_estimator(x, 2, L, j, ref, pairs);
        if (pairs == 0) continue;
        ASSERT_LT(i, r.msd.size());
        EXPECT_EQ(r.lag_samples[i], j * std::pow(2.0, L));
        EXPECT_NEAR(r.pairs[i], pairs, 1e-12 * pairs);
        if (pairs != std::floor(pairs)) ++flushed;
        worst = std::max(worst, std::fabs(r.msd[i] / ref - 1));
        ++i;
      }
    EXPECT_EQ(i, r.msd.size());
    EXPECT_GT(flushed, 0u);  // the flush was exercised
    EXPECT_LT(worst, 1e-12);
  }
}

// The mean of b identical displacements is the displacement: block averaging leaves a
// ballistic msd exact at every lag, flush included.
TEST(MultiTauMsd, BallisticIsExactAtEveryLevel) {
  const std::size_t n = 100003;
  const double v = 0.37;
  std::vector<double> x(n);
  for (std::size_t i = 0; i < n; ++i) x[i] = -5.0 + v * static_cast<double>(i);
  const MsdResult r = run(x, n).result();
  double worst = 0;
  for (std::size_t i = 0; i < r.msd.size(); ++i) {
    const double ref = v * r.lag_samples[i] * v * r.lag_samples[i];
    worst = std::max(worst, std::fabs(r.msd[i] / ref - 1));
  }
  EXPECT_GT(r.lag_samples.back(), n / 2.0);
  EXPECT_LT(worst, 1e-12);
}

// Random walk with unit steps: at lag T = j b the block-averaged msd is expected to be
// T - (b - 1/b)/3, below the direct one by (b^2 - 1)/(3 b). Over R independent walks, the
// mean of (direct - multi-tau) must match that within 5 standard errors at every lag.
TEST(MultiTauMsd, RandomWalkSmoothingMatchesTheory) {
  const std::size_t n = 1 << 15;
  const int walks = 24;
  MultiTauConfig c;
  c.max_lag_samples = n;
  std::vector<double> lags, sum, sum2;
  for (int w = 0; w < walks; ++w) {
    const auto x = random_walk(n, 100 + w);
    MultiTauMsd mt(c);
    for (double v : x) mt.add(v);
    const MsdResult r = mt.result();
    if (w == 0) {
      lags = r.lag_samples;
      sum.assign(lags.size(), 0.0);
      sum2.assign(lags.size(), 0.0);
    }
    for (std::size_t i = 0; i < lags.size(); ++i) {
      if (lags[i] > n / 8.0) break;
      const double d = direct_msd(x, static_cast<std::size_t>(lags[i])) - r.msd[i];
      sum[i] += d;
      sum2[i] += d * d;
    }
  }
  int checked = 0;
  double worst_sigma = 0, worst_rel_bias = 0;
  for (std::size_t i = 0; i < lags.size() && lags[i] <= n / 8.0; ++i) {
    const double T = lags[i];
    // level of this lag: b = smallest power of 2 with T / b < 16 and (b = 1 or T / b >= 8)
    double b = 1;
    while (T / b >= 16) b *= 2;
    const double expected = (b - 1 / b) / 3;
    const double mean = sum[i] / walks;
    const double se = std::sqrt(std::max(sum2[i] / walks - mean * mean, 0.0) / (walks - 1));
    if (b == 1) {
      EXPECT_NEAR(mean, 0.0, 1e-9 * T);  // level 0: no smoothing at all
      continue;
    }
    const double sigmas = std::fabs(mean - expected) / se;
    worst_sigma = std::max(worst_sigma, sigmas);
    worst_rel_bias = std::max(worst_rel_bias, expected / T);
    EXPECT_LT(sigmas, 5.0) << "lag " << T << " block " << b << ": direct - multi-tau = " << mean
                           << " +- " << se << ", expected " << expected;
    // and the relative bias is the advertised b/(3T) <= 1/(3 j) <= 1/24
    EXPECT_LE(expected / T, 1.0 / 24 + 1e-12);
    ++checked;
  }
  RecordProperty("smoothing_worst_sigma", sci(worst_sigma));
  RecordProperty("smoothing_worst_relative_bias", sci(worst_rel_bias));
  EXPECT_GT(checked, 50);
}

// Channels: the averaged msd is the mean of the per-channel ones, and each channel's is bit
// for bit what a one-channel correlator gives.
TEST(MultiTauMsd, ChannelsAverageAndPerChannelResults) {
  const std::size_t n = 4099;
  const int k = 3;
  std::vector<std::vector<double>> x = {random_walk(n, 7), random_walk(n, 8, 0.3),
                                        random_walk(n, 9, -1.0)};
  MultiTauConfig c;
  c.channels = k;
  c.max_lag_samples = n;
  c.per_channel = true;
  MultiTauMsd all(c);
  c.per_channel = false;
  MultiTauMsd avg(c);
  for (std::size_t t = 0; t < n; ++t) {
    const double v[3] = {x[0][t], x[1][t], x[2][t]};
    all.add(v);
    avg.add(v);
  }
  const MsdResult ra = all.result(), rv = avg.result();
  ASSERT_EQ(ra.msd.size(), rv.msd.size());
  ASSERT_EQ(ra.msd_per_channel.size(), ra.msd.size() * k);
  for (int ch = 0; ch < k; ++ch) {
    const MsdResult r1 = run(x[ch], n).result();
    ASSERT_EQ(r1.msd.size(), ra.msd.size());
    for (std::size_t i = 0; i < r1.msd.size(); ++i)
      EXPECT_EQ(r1.msd[i], ra.msd_per_channel[i * k + ch]) << "lag " << r1.lag_samples[i];
  }
  for (std::size_t i = 0; i < ra.msd.size(); ++i) {
    EXPECT_NEAR(ra.msd[i], rv.msd[i], 1e-13 * rv.msd[i]);
    const double mean =
        (ra.msd_per_channel[3 * i] + ra.msd_per_channel[3 * i + 1] + ra.msd_per_channel[3 * i + 2]) / 3;
    EXPECT_NEAR(ra.msd[i], mean, 1e-13 * mean);
  }
}

// Bounded memory: the state is fixed by the configuration, not by the number of samples.
TEST(MultiTauMsd, StateSizeDoesNotGrowWithSamples) {
  MultiTauConfig c;
  c.channels = 4;
  c.max_lag_samples = 1ull << 30;  // an hour at 3.4 us per sample
  MultiTauMsd mt(c);
  std::vector<double> s0, s1, s2;
  mt.save(s0);
  std::vector<double> v(4, 0.0);
  for (int i = 0; i < 10; ++i) mt.add(v.data());
  mt.save(s1);
  for (int i = 0; i < 200000; ++i) {
    v[i % 4] += 1;
    mt.add(v.data());
  }
  mt.save(s2);
  EXPECT_EQ(s0.size(), s1.size());
  EXPECT_EQ(s1.size(), s2.size());
  // L (p m K ring + K accumulator + 2 counters + 3 p sums) + header, L = 28 levels
  const std::size_t L = mt.levels(), p = 16, m = 2, K = 4;
  EXPECT_EQ(L, 28u);
  EXPECT_EQ(s2.size(), 6 + L * (p * m * K + K + 2 + 3 * p));
  RecordProperty("state_doubles", sci(s2.size()));
}

TEST(MultiTauMsd, RejectsBadConfiguration) {
  MultiTauConfig c;
  c.points_per_level = 15;  // not a multiple of m = 2
  EXPECT_THROW(MultiTauMsd{c}, std::invalid_argument);
  c = MultiTauConfig{};
  c.channels = 0;
  EXPECT_THROW(MultiTauMsd{c}, std::invalid_argument);
}

}  // namespace
}  // namespace vd
