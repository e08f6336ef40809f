// Helpers shared by the observers: their exact state as flat doubles (for checkpoints), and
// the compensated sum that keeps long accumulations accurate.
#pragma once

#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace vd::flat {

// Neumaier's compensated sum: the error stays O(eps |sum|) over the 1e8 terms of a run
// instead of growing with their number.
inline void add_compensated(double& sum, double& comp, double x) {
  const double t = sum + x;
  comp += std::fabs(sum) >= std::fabs(x) ? (sum - t) + x : (x - t) + sum;
  sum = t;
}

// a saved state being read: every read is checked against its end, so a state shorter than
// what its counts imply is refused (std::invalid_argument), never read past
class Cursor {
 public:
  Cursor(const double* begin, const double* end) : in_(begin), end_(end) {}
  explicit Cursor(const std::vector<double>& v) : Cursor(v.data(), v.data() + v.size()) {}
  double next() {
    if (in_ == end_) throw std::invalid_argument("saved state: ends early (truncated or corrupted)");
    return *in_++;
  }
  const double* position() const { return in_; }
  std::size_t remaining() const { return static_cast<std::size_t>(end_ - in_); }
  bool at_end() const { return in_ == end_; }

 private:
  const double* in_;
  const double* end_;
};

inline double next(Cursor& in) { return in.next(); }

// integers go through doubles exactly below 2^53
inline std::uint64_t next_count(Cursor& in, const char* who) {
  const double v = next(in);
  if (!(v >= 0 && v < 9007199254740992.0 && v == std::floor(v)))
    throw std::invalid_argument(std::string(who) + "::load: corrupt count in saved state");
  return static_cast<std::uint64_t>(v);
}

// the length of a saved array of `numbers_per_item` numbers an item: a count no larger than
// what the state still holds, so a corrupt length is refused before anything is allocated
inline std::size_t next_length(Cursor& in, const char* who, std::size_t numbers_per_item = 1) {
  const std::uint64_t n = next_count(in, who);
  if (n > in.remaining() / numbers_per_item)
    throw std::invalid_argument(std::string(who) + "::load: a saved length of " + std::to_string(n) +
                                " is longer than the saved state");
  return static_cast<std::size_t>(n);
}

// a number that is finite in every state the object can reach
inline double next_finite(Cursor& in, const char* who) {
  const double v = next(in);
  if (!std::isfinite(v)) throw std::invalid_argument(std::string(who) + "::load: a non-finite number in saved state");
  return v;
}

}  // namespace vd::flat
