// Helpers shared by the observers: their exact state as flat doubles (for checkpoints), and
// the compensated sum that keeps long accumulations accurate.
#pragma once

#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace vd::flat {

// Neumaier's compensated sum: the error stays O(eps |sum|) over the 1e8 terms of a run
// instead of growing with their number.
inline void add_compensated(double& sum, double& comp, double x) {
  const double t = sum + x;
  comp += std::fabs(sum) >= std::fabs(x) ? (sum - t) + x : (x - t) + sum;
  sum = t;
}

inline double next(const double*& in) { return *in++; }

// integers go through doubles exactly below 2^53
inline std::uint64_t next_count(const double*& in, const char* who) {
  const double v = next(in);
  if (!(v >= 0 && v < 9007199254740992.0 && v == std::floor(v)))
    throw std::invalid_argument(std::string(who) + "::load: corrupt count in saved state");
  return static_cast<std::uint64_t>(v);
}

}  // namespace vd::flat
