#include "observables/angles.hpp"

#include "observables/flat_state.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace vd {
namespace {

using flat::add_compensated;
using flat::next;
using flat::next_count;
using flat::next_finite;
using flat::next_length;

constexpr double kTag = 0x414e47;  // "ANG"

}  // namespace

GrainAngles::GrainAngles(double r_min_m) : r_min_m_(r_min_m) {
  if (!(r_min_m > 0))
    throw std::invalid_argument("GrainAngles: r_min_m = " + std::to_string(r_min_m) +
                                ": must be > 0");
}

void GrainAngles::sample(const GrainState& g, double t_s) {
  const std::size_t n = g.slot_of_id.size();
  if (g.size() != n)
    throw std::logic_error("GrainAngles::sample: " + std::to_string(g.size()) + " slots but " +
                           std::to_string(n) + " ids");
  const bool first = samples_ == 0;
  if (first) {
    a_.assign(n, 0.0);
    turns_.assign(n, 0.0);
    theta_.assign(n, 0.0);
    thetadot_.assign(n, 0.0);
  } else if (n != a_.size()) {
    throw std::invalid_argument("GrainAngles::sample: the bed has " + std::to_string(n) +
                                " grains, the first sample had " + std::to_string(a_.size()) +
                                ": the grain set must not change");
  } else if (!(t_s > t_last_s_)) {
    throw std::invalid_argument("GrainAngles::sample: t_s = " + std::to_string(t_s) +
                                " s is not after the last sample at " +
                                std::to_string(t_last_s_) + " s");
  }
  constexpr double pi = std::numbers::pi;
  for (std::size_t s = 0; s < n; ++s) {
    const GrainId id = g.id[s];
    const double a = std::atan2(g.y[s], g.x[s]);
    if (!first) {
      // the increment a - a_old wrapped into (-pi, pi]: a turn across the cut at +-pi
      const double raw = a - a_[id];
      if (raw > pi) turns_[id] -= 1;
      else if (raw <= -pi) turns_[id] += 1;
    }
    a_[id] = a;
    theta_[id] = a + 2 * pi * turns_[id];
    thetadot_[id] = thetadot(g.x[s], g.y[s], g.vx[s], g.vy[s], r_min_m_);
  }
  double sum = 0;
  for (std::size_t id = 0; id < n; ++id) sum += thetadot_[id];  // id order: slot-independent
  const double omega = n ? sum / static_cast<double>(n) : 0.0;
  if (!first) add_compensated(theta_c_, theta_c_comp_, 0.5 * (t_s - t_last_s_) * (omega_c_ + omega));
  omega_c_ = omega;
  t_last_s_ = t_s;
  ++samples_;
}

void GrainAngles::save(std::vector<double>& out) const {
  out.insert(out.end(), {kTag, r_min_m_, static_cast<double>(a_.size()),
                         static_cast<double>(samples_), omega_c_, theta_c_, theta_c_comp_,
                         t_last_s_});
  out.insert(out.end(), a_.begin(), a_.end());
  out.insert(out.end(), turns_.begin(), turns_.end());
  out.insert(out.end(), theta_.begin(), theta_.end());
  out.insert(out.end(), thetadot_.begin(), thetadot_.end());
}

void GrainAngles::load(flat::Cursor& in) {
  if (next(in) != kTag)
    throw std::invalid_argument("GrainAngles::load: the saved state is not a GrainAngles'");
  if (next(in) != r_min_m_)
    throw std::invalid_argument("GrainAngles::load: saved r_min_m differs from this object's");
  const std::size_t N = next_length(in, "GrainAngles", 4);
  samples_ = next_count(in, "GrainAngles");
  omega_c_ = next_finite(in, "GrainAngles");
  theta_c_ = next_finite(in, "GrainAngles");
  theta_c_comp_ = next_finite(in, "GrainAngles");
  t_last_s_ = next_finite(in, "GrainAngles");
  a_.resize(N);
  turns_.resize(N);
  theta_.resize(N);
  thetadot_.resize(N);
  for (auto* v : {&a_, &turns_, &theta_, &thetadot_})
    for (auto& x : *v) x = next_finite(in, "GrainAngles");
}

}  // namespace vd
