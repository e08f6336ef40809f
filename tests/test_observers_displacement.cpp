// DisplacementHistogram against the stored displacements: moments by two passes in long
// double, the histogram by binning the same numbers into the class's own bins, and a
// numpy-style histogram of the scaled displacements on independent bins.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <random>
#include <vector>

#include "observables/displacement_histogram.hpp"

#include "tests/observer_test_util.hpp"

namespace vd {
namespace {

struct Moments {
  double mean, sd, skew, kurt;
};

Moments two_pass(const std::vector<double>& d) {
  long double m = 0;
  for (double v : d) m += v;
  m /= d.size();
  long double m2 = 0, m3 = 0, m4 = 0;
  for (double v : d) {
    const long double e = v - m;
    m2 += e * e;
    m3 += e * e * e;
    m4 += e * e * e * e;
  }
  m2 /= d.size();
  m3 /= d.size();
  m4 /= d.size();
  return {static_cast<double>(m), static_cast<double>(std::sqrt(m2)),
          static_cast<double>(m3 / (m2 * std::sqrt(m2))), static_cast<double>(m4 / (m2 * m2))};
}

std::vector<double> walk(std::size_t n, bool laplace, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::exponential_distribution<double> e(1.0);
  std::vector<double> x(n);
  double s = 100.0;
  for (std::size_t i = 0; i < n; ++i) {
    x[i] = s;
    // Laplace of unit variance: exponential of rate sqrt 2 with a random sign
    const double step = laplace ? (rng() & 1 ? 1 : -1) * e(rng) / std::sqrt(2.0) : g(rng);
    s += 0.01 * step + 0.002;  // and a drift, so the distribution is not centred at 0
  }
  return x;
}

void check_series(bool laplace) {
  const std::size_t n = 200000;
  const auto x = walk(n, laplace, laplace ? 41 : 42);
  DisplacementHistogramConfig c;
  c.lags_samples = {1, 10, 100, 1000};
  DisplacementHistogram h(c);
  for (double v : x) h.add(v);
  ASSERT_EQ(h.lags(), 4u);
  for (std::size_t li = 0; li < h.lags(); ++li) {
    const std::size_t T = c.lags_samples[li];
    std::vector<double> d;
    for (std::size_t t = T; t < n; ++t) d.push_back(x[t] - x[t - T]);  // as the class does
    const DisplacementDistribution r = h.result(li);
    const Moments ref = two_pass(d);
    SCOPED_TRACE(std::string(laplace ? "laplace" : "gauss") + " lag " + std::to_string(T));
    EXPECT_EQ(r.count, static_cast<double>(d.size()));
    EXPECT_LT(std::fabs(r.mean - ref.mean) / ref.sd, 1e-10);
    EXPECT_LT(std::fabs(r.std / ref.sd - 1), 1e-10);
    EXPECT_LT(std::fabs(r.skewness - ref.skew), 1e-10);
    EXPECT_LT(std::fabs(r.kurtosis - ref.kurt), 1e-10);
    const double e_mom = std::max({std::fabs(r.mean - ref.mean) / ref.sd, std::fabs(r.std / ref.sd - 1),
                                   std::fabs(r.skewness - ref.skew), std::fabs(r.kurtosis - ref.kurt)});
    ::testing::Test::RecordProperty("moments_" + std::to_string(laplace) + "_" + std::to_string(T), sci(e_mom));
    // the population: Gaussian 3; a sum of T Laplace steps 3 + 3/T
    const double kurt = 3 + (laplace ? 3.0 / T : 0.0);
    EXPECT_NEAR(r.kurtosis, kurt, laplace && T == 1 ? 0.6 : 0.15);

    // the same numbers in the class's bins: identical counts (an edge tie could move one)
    std::vector<double> counts(r.counts.size(), 0.0);
    for (double v : d) {
      const double k = std::floor((v - r.lo) / r.bin_width);
      ASSERT_GE(k, 0);
      ASSERT_LT(k, counts.size());
      counts[static_cast<std::size_t>(k)] += 1;
    }
    double moved = 0, total = 0;
    for (std::size_t k = 0; k < counts.size(); ++k) {
      moved += std::fabs(counts[k] - r.counts[k]);
      total += r.counts[k];
    }
    EXPECT_EQ(total, static_cast<double>(d.size()));  // nothing lost, ever
    EXPECT_LE(moved, 2.0);
    ::testing::Test::RecordProperty("moved_" + std::to_string(laplace) + "_" + std::to_string(T), sci(moved));

    // numpy-style: histogram of u = (d - mean)/std on 48 bins over [-6, 6], against the
    // fine bins assigned by their centre; a coarse bin may differ by the counts of the two
    // fine bins that straddle its edges
    const int nb = 48;
    const double lo = -6, w = 12.0 / nb;
    std::vector<double> direct(nb, 0.0), rebinned(nb, 0.0), straddle(nb + 1, 0.0);
    for (double v : d) {
      const double u = (v - ref.mean) / ref.sd;
      const double k = std::floor((u - lo) / w);
      if (k >= 0 && k < nb) direct[static_cast<std::size_t>(k)] += 1;
    }
    const double du = r.bin_width / r.std;  // fine bin width in u
    for (std::size_t k = 0; k < r.u.size(); ++k) {
      const double kc = std::floor((r.u[k] - lo) / w);
      if (kc >= 0 && kc < nb) rebinned[static_cast<std::size_t>(kc)] += r.counts[k];
      const double ka = (r.u[k] - du / 2 - lo) / w, kb = (r.u[k] + du / 2 - lo) / w;
      if (std::floor(ka) != std::floor(kb) && kb >= 0 && ka <= nb)
        straddle[static_cast<std::size_t>(std::clamp(std::floor(kb), 0.0, double(nb)))] += r.counts[k];
    }
    double worst = 0;
    for (int k = 0; k < nb; ++k) {
      const double err = std::fabs(direct[k] - rebinned[k]);
      EXPECT_LE(err, straddle[k] + straddle[k + 1]) << "coarse bin " << k;
      worst = std::max(worst, err / d.size());
    }
    ::testing::Test::RecordProperty("rebin_worst_" + std::to_string(laplace) + "_" + std::to_string(T), sci(worst));
    // and the density integrates to one over the bins
    double integral = 0;
    for (std::size_t k = 0; k < r.density.size(); ++k) integral += r.density[k] * du;
    EXPECT_NEAR(integral, 1.0, 1e-12);
  }
}

TEST(DisplacementHistogram, GaussianWalkMatchesDirect) { check_series(false); }
TEST(DisplacementHistogram, LaplaceWalkMatchesDirect) { check_series(true); }

// The first displacements are all zero (a bed at rest), then the series moves: the pilot
// has no spread, the range must grow from its fallback width without losing a count.
TEST(DisplacementHistogram, RangeGrowsFromAPilotWithoutSpread) {
  DisplacementHistogramConfig c;
  c.lags_samples = {5};
  c.pilot = 100;
  DisplacementHistogram h(c);
  std::mt19937_64 rng(43);
  std::normal_distribution<double> g(0.0, 1.0);
  double s = 0;
  std::vector<double> x;
  for (int i = 0; i < 20000; ++i) {
    if (i > 1000) s += g(rng);
    x.push_back(s);
    h.add(s);
  }
  const auto r = h.result(0);
  double total = 0;
  for (double v : r.counts) total += v;
  EXPECT_EQ(total, 20000.0 - 5);
  std::vector<double> d;
  for (std::size_t t = 5; t < x.size(); ++t) d.push_back(x[t] - x[t - 5]);
  const Moments ref = two_pass(d);
  EXPECT_LT(std::fabs(r.std / ref.sd - 1), 1e-10);
  // the range, doubled from 2^-30 about the pilot's centre 0, covers the largest
  // displacement with less than a factor 2 to spare
  double big = 0;
  for (double v : d) big = std::max(big, std::fabs(v));
  const double half_width = r.counts.size() * r.bin_width / 2;
  EXPECT_EQ(r.lo, -half_width);
  EXPECT_GT(half_width, big);
  EXPECT_LE(half_width, 2 * big);
}

// K channels pool into one distribution: the same moments as one long series of their
// displacements.
TEST(DisplacementHistogram, ChannelsArePooled) {
  const auto a = walk(30000, false, 44), b = walk(30000, true, 45);
  DisplacementHistogramConfig c;
  c.lags_samples = {3, 50};
  c.channels = 2;
  DisplacementHistogram h(c);
  for (std::size_t t = 0; t < a.size(); ++t) {
    const double v[2] = {a[t], b[t]};
    h.add(v);
  }
  for (std::size_t li = 0; li < 2; ++li) {
    const std::size_t T = c.lags_samples[li];
    std::vector<double> d;
    for (std::size_t t = T; t < a.size(); ++t) {
      d.push_back(a[t] - a[t - T]);
      d.push_back(b[t] - b[t - T]);
    }
    const auto r = h.result(li);
    const Moments ref = two_pass(d);
    EXPECT_EQ(r.count, static_cast<double>(d.size()));
    EXPECT_LT(std::fabs(r.std / ref.sd - 1), 1e-10);
    EXPECT_LT(std::fabs(r.kurtosis - ref.kurt), 1e-10);
  }
}

TEST(DisplacementHistogram, RejectsBadConfiguration) {
  DisplacementHistogramConfig c;
  EXPECT_THROW(DisplacementHistogram{c}, std::invalid_argument);  // no lags
  c.lags_samples = {10};
  c.bins = 1002;
  EXPECT_THROW(DisplacementHistogram{c}, std::invalid_argument);  // not a multiple of 4
}

}  // namespace
}  // namespace vd
