// SlowComponent, Spectrum, Covariance and RunningVariance against direct computations on
// stored series (long double, two passes, exact phases).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "observables/covariance.hpp"
#include "observables/slow_component.hpp"
#include "observables/spectrum.hpp"

#include "tests/observer_test_util.hpp"

namespace vd {
namespace {

constexpr double kPi = std::numbers::pi;

std::vector<double> noisy_signal(std::size_t n, unsigned seed, double mean, double sd) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(mean, sd);
  std::vector<double> x(n);
  for (auto& v : x) v = g(rng);
  return x;
}

// ---- SlowComponent ----

// Omega_s[n] = (1/W)(w_n/2 + w_{n+1} + ... + w_{n+W-1} + w_{n+W}/2) and its trapezoid
// integral, summed directly in long double for every output.
TEST(SlowComponent, MatchesDirectTrapezoidAverage) {
  const double dt = 1e-3;
  const auto w = noisy_signal(20000, 11, 0.3, 2.0);
  SlowComponent sc(dt, 0.137);
  ASSERT_EQ(sc.window_samples(), 137u);
  EXPECT_DOUBLE_EQ(sc.tau_s(), 0.137);
  const std::size_t W = 137;
  long double theta = 0, prev = 0;
  double worst_omega = 0, worst_theta = 0;
  std::size_t outputs = 0;
  for (std::size_t i = 0; i < w.size(); ++i) {
    const auto out = sc.add(w[i]);
    if (i < W) {
      EXPECT_FALSE(out.has_value());
      continue;
    }
    ASSERT_TRUE(out.has_value());
    const std::size_t n = i - W;
    EXPECT_EQ(out->index, n);
    long double s = 0.5L * w[n] + 0.5L * w[n + W];
    for (std::size_t k = n + 1; k < n + W; ++k) s += w[k];
    const long double ref = s / W;
    if (n > 0) theta += 0.5L * dt * (prev + ref);
    prev = ref;
    worst_omega = std::max(worst_omega, static_cast<double>(std::fabs(out->omega_s - ref)));
    worst_theta = std::max(worst_theta, static_cast<double>(std::fabs(out->theta_s - theta)));
    ++outputs;
  }
  EXPECT_EQ(outputs, w.size() - W);
  RecordProperty("omega_s_worst_abs_error", sci(worst_omega));
  RecordProperty("theta_s_worst_abs_error", sci(worst_theta));
  EXPECT_LT(worst_omega, 1e-14);  // |Omega| ~ 2: a few eps
  EXPECT_LT(worst_theta, 1e-13);  // Theta_s ~ 6 after 2e4 terms, compensated
}

// The trapezoid window is the Theta_c difference: Omega_s[n] = (Theta_c[n+W] - Theta_c[n])/tau.
TEST(SlowComponent, IsTheDifferenceOfTheTrapezoidIntegral) {
  const double dt = 0.01;
  const auto w = noisy_signal(3000, 12, -1.0, 1.0);
  SlowComponent sc(dt, 0.5);
  std::vector<long double> theta_c(w.size(), 0.0L);
  for (std::size_t i = 1; i < w.size(); ++i)
    theta_c[i] = theta_c[i - 1] + 0.5L * dt * (static_cast<long double>(w[i - 1]) + w[i]);
  const std::size_t W = sc.window_samples();
  double worst = 0;
  for (std::size_t i = 0; i < w.size(); ++i)
    if (auto out = sc.add(w[i]))
      worst = std::max(worst, static_cast<double>(std::fabs(
                                  out->omega_s - (theta_c[i] - theta_c[i - W]) / (W * dt))));
  EXPECT_LT(worst, 1e-13);
}

// 4e6 samples of a signal with a large mean: the running window sum keeps the error of one
// summation of W numbers (re-summed every W samples), where a plain running sum drifts.
TEST(SlowComponent, NoDriftOverMillionsOfSamples) {
  const std::size_t n = 4000000, W = 1000;
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  SlowComponent sc(1.0, static_cast<double>(W));
  std::vector<double> ring(W + 1);
  double naive = 0, worst = 0, worst_naive = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double w = 1000.0 + u(rng) * 0.001 * (1 + i % 7);
    if (i > W) naive -= ring[i % (W + 1)];  // sample i - W - 1, about to be overwritten
    ring[i % (W + 1)] = w;
    naive += w;
    const auto out = sc.add(w);
    if (out && i > n - 5 * W) {
      long double s = 0.5L * ring[(i - W) % (W + 1)] + 0.5L * w;
      for (std::size_t k = i - W + 1; k < i; ++k) s += ring[k % (W + 1)];
      const long double ref = s / W;
      worst = std::max(worst, static_cast<double>(std::fabs(out->omega_s - ref)));
      // the plain running sum of the same window (W + 1 samples, ends not halved)
      long double full = 0;
      for (std::size_t k = i - W; k <= i; ++k) full += ring[k % (W + 1)];
      worst_naive = std::max(worst_naive, static_cast<double>(std::fabs(naive - full) / W));
    }
  }
  RecordProperty("long_run_worst_abs_error", sci(worst));
  RecordProperty("plain_running_sum_error", sci(worst_naive));
  EXPECT_LT(worst, 1e-12);  // Omega_s ~ 1000: relative 1e-15
}

TEST(SlowComponent, RejectsBadWindow) {
  EXPECT_THROW(SlowComponent(1e-3, 0.0), std::invalid_argument);
  EXPECT_THROW(SlowComponent(1.0, 0.2), std::invalid_argument);  // rounds to 0 samples
}

// ---- Spectrum ----

// Direct transform: dt sum_n w_n e^{i 2 pi a n}, phase a n mod 1 from exact integer
// arithmetic, sin/cos and the sum in long double.
void direct_transform(const std::vector<double>& w, double dt, double f, long double& re,
                      long double& im) {
  const double a0 = f * dt;
  const long double a = a0 - std::floor(a0);  // as the class reduces it
  re = im = 0;
  for (std::size_t n = 0; n < w.size(); ++n) {
    long double t = std::fmod(static_cast<long double>(n) * a, 1.0L);
    const long double phi = 2 * std::numbers::pi_v<long double> * t;
    re += w[n] * std::cos(phi);
    im += w[n] * std::sin(phi);
  }
  re *= dt;
  im *= dt;
}

// Tolerance: each phasor is within ~kAnchor eps of exact and the sums are plain over blocks
// of kAnchor, so |error| <~ 2 kAnchor eps dt sum|w| = 6e-14 dt sum|w|; we allow 1e-12.
TEST(Spectrum, MatchesDirectTransform) {
  const double dt = 1e-3;
  const std::size_t n = 30011;
  auto w = noisy_signal(n, 21, 0.4, 1.0);
  for (std::size_t i = 0; i < n; ++i) w[i] += 2 * std::cos(2 * kPi * 37.0 * i * dt);
  Spectrum sp = Spectrum::log_spaced(dt, n * dt, 60);
  EXPECT_NEAR(sp.frequencies_hz().front(), 1 / (n * dt), 1e-12);
  EXPECT_EQ(sp.frequencies_hz().back(), 0.5 / dt);
  for (double v : w) sp.add(v);
  std::vector<double> re, im;
  sp.transform(re, im);
  const auto s = sp.power();
  long double abs_sum = 0;
  for (double v : w) abs_sum += std::fabs(v);
  const double scale = static_cast<double>(abs_sum) * dt;
  const double t_total = n * dt;
  double worst = 0, worst_s = 0;
  for (std::size_t k = 0; k < re.size(); ++k) {
    long double rr, ri;
    direct_transform(w, dt, sp.frequencies_hz()[k], rr, ri);
    const double err = std::hypot(static_cast<double>(re[k] - rr), static_cast<double>(im[k] - ri));
    worst = std::max(worst, err / scale);
    const long double ref_s = (rr * rr + ri * ri) / (2 * std::numbers::pi_v<long double> * t_total);
    worst_s = std::max(worst_s, static_cast<double>(std::fabs(s[k] - ref_s) / ref_s));
  }
  RecordProperty("transform_worst_error_over_dt_sum_abs", sci(worst));
  RecordProperty("power_worst_relative_error", sci(worst_s));
  EXPECT_LT(worst, 1e-12);
  EXPECT_LT(worst_s, 1e-8);  // S can be small where the transform nearly cancels
}

// A cosine on a frequency of the set, 4e6 samples, exact input phase. The transform is
// dt sum cos(2 pi a n) e^{i 2 pi a n} = dt N/2 + (dt/2) (1 - e^{i 4 pi a N}) / (1 - e^{i 4 pi a})
// in closed form (N a power of 2, so 2 a N is exact): phase drift of the phasors would show.
TEST(Spectrum, LongRunKeepsThePhase) {
  const double dt = 1.35e-5 * 7;
  const std::size_t n = 1 << 22;
  const std::vector<double> f = {0.31 / dt, 0.4999 / dt, 0.0123 / dt, 37.5};
  Spectrum sp(dt, f);
  const double a = f[1] * dt;
  for (std::size_t i = 0; i < n; ++i) {
    const double t = std::fmod(static_cast<long double>(i) * a, 1.0L);
    sp.add(std::cos(2 * kPi * t));
  }
  std::vector<double> re, im;
  sp.transform(re, im);
  using LD = long double;
  const LD two_pi = 2 * std::numbers::pi_v<LD>;
  const LD th = 2 * two_pi * a;                                          // 4 pi a
  const LD thn = two_pi * std::fmod(2 * static_cast<LD>(a) * n, 1.0L);  // 4 pi a N mod 2 pi
  // (1 - e^{i thn}) / (1 - e^{i th})
  const LD nr = 1 - std::cos(thn), ni = -std::sin(thn);
  const LD dr = 1 - std::cos(th), di = -std::sin(th);
  const LD den = dr * dr + di * di;
  const LD ref_re = dt * (n / 2.0L + 0.5L * (nr * dr + ni * di) / den);
  const LD ref_im = dt * 0.5L * (ni * dr - nr * di) / den;
  const double err = std::hypot(static_cast<double>(re[1] - ref_re), static_cast<double>(im[1] - ref_im));
  const double peak = n * dt / 2;
  RecordProperty("long_run_error_over_peak", sci(err / peak));
  EXPECT_LT(err / peak, 1e-12);
  const double s_peak = static_cast<double>((ref_re * ref_re + ref_im * ref_im) / (two_pi * n * dt));
  EXPECT_NEAR(sp.power()[1], s_peak, 1e-11 * s_peak);
}

// S of a white noise of variance s^2 sampled at dt averages to s^2 dt / (2 pi).
TEST(Spectrum, WhiteNoiseLevel) {
  const double dt = 1e-3, sd = 0.5;
  const std::size_t n = 1 << 16;
  const auto w = noisy_signal(n, 22, 0.0, sd);
  Spectrum sp = Spectrum::log_spaced(dt, n * dt, 200);
  for (double v : w) sp.add(v);
  const auto s = sp.power();
  double mean = 0;
  for (double v : s) mean += v;
  mean /= s.size();
  // 200 values, each exponentially distributed: the mean is within ~4 / sqrt(200) = 28 %
  EXPECT_NEAR(mean, sd * sd * dt / (2 * kPi), 0.3 * sd * sd * dt / (2 * kPi));
}

// ---- Covariance and RunningVariance ----

TEST(Covariance, MatchesTwoPassFormulas) {
  const std::size_t n = 1000000;
  std::mt19937_64 rng(31);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<double> x(n), y(n);
  double s = 1e6;  // random walks far from zero, the hard case for raw sums
  for (std::size_t i = 0; i < n; ++i) {
    s += g(rng) * 0.01;
    x[i] = s;
    y[i] = 0.6 * s - 2e5 + 0.05 * g(rng);
  }
  Covariance c;
  for (std::size_t i = 0; i < n; ++i) c.add(x[i], y[i]);
  // the reference shifts too: a long double sum of 1e6 values near 1e6 would be off by
  // ~1e-11 in the mean, more than what is tested
  long double mx = 0, my = 0;
  for (std::size_t i = 0; i < n; ++i) {
    mx += static_cast<long double>(x[i]) - x[0];
    my += static_cast<long double>(y[i]) - y[0];
  }
  mx = mx / n + x[0];
  my = my / n + y[0];
  long double vx = 0, vy = 0, cxy = 0, dd = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const long double a = x[i] - mx, b = y[i] - my;
    vx += a * a;
    vy += b * b;
    cxy += a * b;
    dd += (a - b) * (a - b);
  }
  vx /= n;
  vy /= n;
  cxy /= n;
  dd /= n;
  const long double coef = 1 - dd / (vx + vy);  // the paper's form
  const double e_mean = std::fabs(c.mean_x() - mx) / std::sqrt(vx);
  const double e_vx = std::fabs(c.var_x() / vx - 1), e_vy = std::fabs(c.var_y() / vy - 1);
  const double e_c = std::fabs(c.cov_xy() / cxy - 1);
  const double e_coef = std::fabs(c.coefficient() - coef);
  RecordProperty("mean_error_in_std", sci(e_mean));
  RecordProperty("var_relative_error", sci(std::max(e_vx, e_vy)));
  RecordProperty("coefficient_abs_error", sci(e_coef));
  EXPECT_EQ(c.count(), n);
  EXPECT_LT(e_mean, 1e-10);
  EXPECT_NEAR(c.mean_y(), static_cast<double>(my), 1e-10 * std::sqrt(static_cast<double>(vy)));
  EXPECT_LT(e_vx, 1e-10);
  EXPECT_LT(e_vy, 1e-10);
  EXPECT_LT(e_c, 1e-10);
  EXPECT_LT(e_coef, 1e-10);
}

TEST(Covariance, LimitingCases) {
  Covariance same, opposite, independent, constant;
  std::mt19937_64 rng(32);
  std::normal_distribution<double> g(0.0, 1.0);
  for (int i = 0; i < 200000; ++i) {
    const double a = g(rng), b = g(rng);
    same.add(a + 3, a + 3);
    opposite.add(a, 5 - a);
    independent.add(a, b);
    constant.add(1.0, 2.0);
  }
  EXPECT_NEAR(same.coefficient(), 1.0, 1e-14);
  EXPECT_NEAR(opposite.coefficient(), -1.0, 1e-14);
  EXPECT_NEAR(independent.coefficient(), 0.0, 5 / std::sqrt(200000.0));
  EXPECT_EQ(constant.coefficient(), 0.0);
}

TEST(RunningVariance, MatchesTwoPass) {
  const auto w = noisy_signal(1000000, 33, 250.0, 0.01);  // mean / std = 2.5e4
  RunningVariance v;
  long double m = 0, s2 = 0;
  for (double x : w) {
    v.add(x);
    m += x;
  }
  m /= w.size();
  for (double x : w) s2 += (x - m) * (x - m);
  s2 /= w.size();
  const double err = std::fabs(v.variance() / s2 - 1);
  RecordProperty("variance_relative_error", sci(err));
  EXPECT_NEAR(v.mean(), static_cast<double>(m), 1e-12 * 250);
  EXPECT_LT(err, 1e-12);  // shifted Welford
}

}  // namespace
}  // namespace vd
