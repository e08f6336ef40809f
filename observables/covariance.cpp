#include "observables/covariance.hpp"

#include "observables/flat_state.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace vd {
namespace {

using flat::next;
using flat::next_count;

constexpr double kTagVariance = 0x564152;    // "VAR"
constexpr double kTagCovariance = 0x434f56;  // "COV"

}  // namespace

void RunningVariance::add(double x) {
  if (n_ == 0) shift_ = x;
  x -= shift_;
  ++n_;
  const double d = x - mean_;
  mean_ += d / static_cast<double>(n_);
  m2_ += d * (x - mean_);
}

void RunningVariance::save(std::vector<double>& out) const {
  out.insert(out.end(), {kTagVariance, static_cast<double>(n_), shift_, mean_, m2_});
}

void RunningVariance::load(flat::Cursor& in) {
  if (next(in) != kTagVariance)
    throw std::invalid_argument("RunningVariance::load: the saved state is not a RunningVariance's");
  n_ = next_count(in, "RunningVariance");
  shift_ = next(in);
  mean_ = next(in);
  m2_ = next(in);
}

// Welford for two series: the co-moment uses the x deviation before and the y deviation
// after the mean update, which makes each update exact in exact arithmetic.
void Covariance::add(double x, double y) {
  if (n_ == 0) {
    shift_x_ = x;
    shift_y_ = y;
  }
  x -= shift_x_;
  y -= shift_y_;
  ++n_;
  const double inv_n = 1.0 / static_cast<double>(n_);
  const double dx = x - mean_x_;
  const double dy = y - mean_y_;
  mean_x_ += dx * inv_n;
  mean_y_ += dy * inv_n;
  const double dx_after = x - mean_x_;
  const double dy_after = y - mean_y_;
  m2x_ += dx * dx_after;
  m2y_ += dy * dy_after;
  cxy_ += dx * dy_after;
}

double Covariance::coefficient() const {
  const double denom = m2x_ + m2y_;
  return denom > 0 ? 2.0 * cxy_ / denom : 0.0;
}

void Covariance::save(std::vector<double>& out) const {
  out.insert(out.end(),
             {kTagCovariance, static_cast<double>(n_), shift_x_, shift_y_, mean_x_, mean_y_, m2x_,
              m2y_, cxy_});
}

void Covariance::load(flat::Cursor& in) {
  if (next(in) != kTagCovariance)
    throw std::invalid_argument("Covariance::load: the saved state is not a Covariance's");
  n_ = next_count(in, "Covariance");
  shift_x_ = next(in);
  shift_y_ = next(in);
  mean_x_ = next(in);
  mean_y_ = next(in);
  m2x_ = next(in);
  m2y_ = next(in);
  cxy_ = next(in);
}

}  // namespace vd
