// Distributions of displacements x(t+T) - x(t) at a few lags T, centred and scaled by their
// standard deviation (docs/physics.md: the observables: Theta_c, and theta_i pooled over grains), streamed.
//
// The scaled histogram needs the final mean and std, which a stream knows only at the end,
// and a run cannot keep its displacements for a second pass. So the bins are in absolute
// units and the scaling happens at output: each lag keeps
//  - the moments (count, mean, M2, M3, M4 by the one-pass updates of Pebay, 2008), from
//    which mean, std, skewness and kurtosis come to rounding (~1e-13 against two passes);
//  - a histogram of B bins (default 4096) centred on the mean of a pilot of the first P
//    displacements (default 1000), half-width R pilot stds (default 8, bin = 0.004 std). A
//    displacement outside the range doubles it about the same centre by merging bins in
//    pairs (B is a multiple of 4 so the old range maps onto whole new bins), so no count is
//    ever lost and the memory never grows; only the resolution coarsens, by 2 per doubling.
// result() turns it into the density of u = (x - mean)/std with the final moments, so the
// scaled bins are the absolute ones mapped through that affine map. Rebinning these onto
// other bins is exact up to the fine bins that straddle a new edge.
//
// Memory: a ring of the last T_max + 1 samples of the K channels (T_max = 1e5, K = 1: 0.8 MB;
// K grains pooled costs K times that), plus B + P doubles per lag.
#pragma once

#include "observables/flat_state.hpp"

#include <cstdint>
#include <vector>

namespace vd {

struct DisplacementHistogramConfig {
  std::vector<std::uint64_t> lags_samples;  // T, each >= 1
  int channels = 1;                         // K series, displacements pooled
  int bins = 4096;                          // B, a multiple of 4
  int pilot = 1000;                         // P displacements that fix the first range
  double pilot_half_width_std = 8.0;        // R
};

struct DisplacementDistribution {
  double lag_samples = 0;
  double count = 0;
  double mean = 0, std = 0, skewness = 0, kurtosis = 0;  // kurtosis = <d'^4>/<d'^2>^2 (3: Gaussian)
  double lo = 0, bin_width = 0;     // absolute bins: bin k is [lo + k w, lo + (k+1) w)
  std::vector<double> counts;       // per bin
  std::vector<double> u;            // bin centre, (lo + (k + 1/2) w - mean) / std
  std::vector<double> density;      // of u: counts std / (count w); integrates to 1
};

class DisplacementHistogram {
 public:
  explicit DisplacementHistogram(const DisplacementHistogramConfig& config);

  void add(const double* values);  // one sample of the K channels
  void add(double value) { add(&value); }

  std::size_t lags() const { return lag_.size(); }
  // const: a lag still in its pilot gets its range fixed in a copy
  DisplacementDistribution result(std::size_t lag_index) const;
  std::uint64_t non_finite() const { return non_finite_; }  // skipped displacements

  void save(std::vector<double>& out) const;
  void load(flat::Cursor& in);

 private:
  struct Lag {
    std::uint64_t t = 0;
    double n = 0, mean = 0, m2 = 0, m3 = 0, m4 = 0;
    std::vector<double> pilot;    // until the range is fixed
    bool ranged = false;
    double centre = 0, half_width = 0;
    std::vector<double> counts;
  };
  // a lag's running moments, kept in locals over a sample's channels: in the Lag, every
  // count a bin adds could alias them, and they would go through memory at each channel
  struct Moments {
    double n, mean, m2, m3, m4;
  };
  static void add_moments(Moments& l, double d);
  void bin(Lag& l, double d) const;
  void fix_range(Lag& l) const;

  DisplacementHistogramConfig cfg_;
  std::size_t k_, ring_len_;
  std::vector<double> ring_;  // [ring_len][K]
  std::uint64_t n_ = 0;
  std::uint64_t non_finite_ = 0;
  std::vector<Lag> lag_;
};

}  // namespace vd
