#include "observables/far_collective.hpp"

#include <stdexcept>

#include "observables/flat_state.hpp"

namespace vd {
namespace {
constexpr double kTag = 0x464152;  // "FAR"
}

void FarCollective::sample(const GrainState& g, const std::vector<double>& thetadot_by_id, double t_s) {
  double sum = 0;
  std::size_t outside = 0;
  for (std::size_t id = 0; id < thetadot_by_id.size(); ++id) {  // id order: slot-independent
    const std::size_t s = g.slot_of_id[id];
    if (reach_.contains(g.x[s], g.y[s], g.z[s])) continue;
    sum += thetadot_by_id[id];
    ++outside;
  }
  const double omega = outside ? sum / static_cast<double>(outside) : 0.0;
  if (samples_ > 0) flat::add_compensated(theta_, theta_comp_, 0.5 * (t_s - t_last_s_) * (omega_ + omega));
  omega_ = omega;
  in_reach_ = static_cast<double>(thetadot_by_id.size() - outside);
  t_last_s_ = t_s;
  ++samples_;
}

void FarCollective::save(std::vector<double>& out) const {
  out.insert(out.end(), {kTag, static_cast<double>(samples_), omega_, theta_, theta_comp_, t_last_s_, in_reach_});
}

void FarCollective::load(flat::Cursor& in) {
  if (flat::next(in) != kTag) throw std::invalid_argument("FarCollective::load: the saved state is not a FarCollective's");
  samples_ = flat::next_count(in, "FarCollective");
  omega_ = flat::next(in);
  theta_ = flat::next(in);
  theta_comp_ = flat::next(in);
  t_last_s_ = flat::next_finite(in, "FarCollective");
  in_reach_ = flat::next(in);
}

}  // namespace vd
