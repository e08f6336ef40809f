// Checkpoint and resume of every streaming observer: a run stopped at any sample, saved to
// flat doubles, loaded into a fresh object built with the same configuration and continued,
// must give results bitwise identical to the uninterrupted run. load() must consume exactly
// what save() wrote (so states can be concatenated) and refuse another configuration's state.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "observables/angles.hpp"
#include "observables/covariance.hpp"
#include "observables/displacement_histogram.hpp"
#include "observables/multi_tau.hpp"
#include "observables/slow_component.hpp"
#include "observables/spectrum.hpp"

namespace vd {
namespace {

bool bitwise_equal(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() &&
         (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

std::vector<double> series(std::size_t n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<double> x(n);
  double s = 0;
  for (auto& v : x) v = (s += g(rng));
  return x;
}

// Run `make()` straight through, and again stopped at `stop`, saved (after an unrelated
// prefix, to check that load() starts and ends where it should), loaded into a fresh object
// and continued. `feed(obj, i)` adds sample i; `out(obj)` flattens the results.
template <class Make, class Feed, class Out>
void check_resume(Make make, Feed feed, Out out, std::size_t n, std::size_t stop) {
  auto straight = make();
  for (std::size_t i = 0; i < n; ++i) feed(straight, i);

  auto first = make();
  for (std::size_t i = 0; i < stop; ++i) feed(first, i);
  std::vector<double> state = {1.5, -2.5};  // someone else's state before ours
  first.save(state);
  const std::size_t size = state.size() - 2;
  state.push_back(42.0);  // and after
  auto second = make();
  flat::Cursor in(state.data() + 2, state.data() + state.size());
  second.load(in);
  EXPECT_EQ(in.position(), state.data() + 2 + size);
  // and a state cut short is refused, not read past its end
  auto third = make();
  flat::Cursor cut(state.data() + 2, state.data() + 2 + size - 1);
  EXPECT_THROW(third.load(cut), std::invalid_argument);
  for (std::size_t i = stop; i < n; ++i) feed(second, i);

  EXPECT_TRUE(bitwise_equal(out(straight), out(second)));
  std::vector<double> s1, s2;
  straight.save(s1);
  second.save(s2);
  EXPECT_TRUE(bitwise_equal(s1, s2));
}

TEST(ObserverResume, MultiTauMsd) {
  const auto x = series(30011, 1), y = series(30011, 2);
  MultiTauConfig c;
  c.channels = 2;
  c.max_lag_samples = 30011;
  for (bool per_channel : {false, true}) {
    c.per_channel = per_channel;
    for (std::size_t stop : {1u, 12345u, 16384u}) {
      check_resume([&] { return MultiTauMsd(c); },
                   [&](MultiTauMsd& m, std::size_t i) {
                     const double v[2] = {x[i], y[i]};
                     m.add(v);
                   },
                   [](const MultiTauMsd& m) {
                     const MsdResult r = m.result();
                     std::vector<double> f = r.lag_samples;
                     f.insert(f.end(), r.msd.begin(), r.msd.end());
                     f.insert(f.end(), r.pairs.begin(), r.pairs.end());
                     f.insert(f.end(), r.msd_per_channel.begin(), r.msd_per_channel.end());
                     return f;
                   },
                   x.size(), stop);
    }
  }
}

TEST(ObserverResume, SlowComponent) {
  const auto x = series(50000, 3);
  // the output stream after the resume point must match too: collect it
  std::vector<double> a, b;
  for (std::size_t stop : {5u, 777u, 20000u}) {
    check_resume([] { return SlowComponent(1e-3, 0.257); },
                 [&](SlowComponent& s, std::size_t i) {
                   if (auto o = s.add(x[i]); o && i >= 20000) a.push_back(o->omega_s + o->theta_s);
                 },
                 [](const SlowComponent& s) { return std::vector<double>{s.theta_s()}; },
                 x.size(), stop);
    // a held the straight run's tail, then the resumed run's: the two halves agree
    ASSERT_EQ(a.size() % 2, 0u);
    b.assign(a.begin() + a.size() / 2, a.end());
    a.resize(a.size() / 2);
    EXPECT_TRUE(bitwise_equal(a, b));
    a.clear();
  }
}

TEST(ObserverResume, Spectrum) {
  const auto x = series(20000, 4);
  for (std::size_t stop : {3u, 256u, 9999u}) {
    check_resume([] { return Spectrum::log_spaced(1e-3, 20.0, 50); },
                 [&](Spectrum& s, std::size_t i) { s.add(x[i]); },
                 [](const Spectrum& s) { return s.power(); }, x.size(), stop);
  }
}

TEST(ObserverResume, CovarianceAndVariance) {
  const auto x = series(10000, 5), y = series(10000, 6);
  check_resume([] { return Covariance(); },
               [&](Covariance& c, std::size_t i) { c.add(x[i], y[i]); },
               [](const Covariance& c) {
                 return std::vector<double>{c.mean_x(), c.var_x(), c.var_y(), c.cov_xy(),
                                            c.coefficient()};
               },
               x.size(), 4321);
  check_resume([] { return RunningVariance(); },
               [&](RunningVariance& v, std::size_t i) { v.add(x[i]); },
               [](const RunningVariance& v) { return std::vector<double>{v.mean(), v.variance()}; },
               x.size(), 4321);
}

TEST(ObserverResume, DisplacementHistogram) {
  const auto x = series(20000, 7);
  DisplacementHistogramConfig c;
  c.lags_samples = {1, 30, 2000};
  c.pilot = 500;
  // stops before, inside and after the pilots
  for (std::size_t stop : {10u, 700u, 2300u, 15000u}) {
    check_resume([&] { return DisplacementHistogram(c); },
                 [&](DisplacementHistogram& h, std::size_t i) { h.add(x[i]); },
                 [](const DisplacementHistogram& h) {
                   std::vector<double> f;
                   for (std::size_t l = 0; l < h.lags(); ++l) {
                     const auto r = h.result(l);
                     f.insert(f.end(), {r.count, r.mean, r.std, r.kurtosis, r.lo, r.bin_width});
                     f.insert(f.end(), r.counts.begin(), r.counts.end());
                   }
                   return f;
                 },
                 x.size(), stop);
  }
}

TEST(ObserverResume, GrainAngles) {
  GrainState g;
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> u(-0.04, 0.04);
  for (int i = 0; i < 50; ++i) g.add(u(rng), u(rng), 0.01, 0.002, 2.7e-4, 0);
  // a random walk of positions, precomputed so both runs see the same bed
  std::vector<GrainState> beds;
  for (int k = 0; k < 400; ++k) {
    for (std::size_t s = 0; s < g.size(); ++s) {
      g.vx[s] = u(rng);
      g.vy[s] = u(rng);
      g.x[s] += 0.05 * g.vx[s];
      g.y[s] += 0.05 * g.vy[s];
    }
    beds.push_back(g);
  }
  check_resume([] { return GrainAngles(0.002); },
               [&](GrainAngles& a, std::size_t i) { a.sample(beds[i], 0.01 * i); },
               [](const GrainAngles& a) {
                 std::vector<double> f = a.theta_by_id();
                 f.insert(f.end(), a.thetadot_by_id().begin(), a.thetadot_by_id().end());
                 f.push_back(a.omega_c());
                 f.push_back(a.theta_c());
                 return f;
               },
               beds.size(), 123);
}

TEST(ObserverResume, RefusesAnotherConfiguration) {
  MultiTauConfig c;
  MultiTauMsd a(c);
  std::vector<double> s;
  a.save(s);
  c.points_per_level = 32;
  MultiTauMsd b(c);
  flat::Cursor in(s);
  EXPECT_THROW(b.load(in), std::invalid_argument);

  SlowComponent sc(1e-3, 0.1);
  s.clear();
  sc.save(s);
  Spectrum sp = Spectrum::log_spaced(1e-3, 10.0, 20);
  in = flat::Cursor(s);
  EXPECT_THROW(sp.load(in), std::invalid_argument);  // wrong class
  SlowComponent other(1e-3, 0.2);
  in = flat::Cursor(s);
  EXPECT_THROW(other.load(in), std::invalid_argument);  // other window
}

}  // namespace
}  // namespace vd
