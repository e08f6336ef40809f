// Reading a checkpoint's flat numbers with their bounds checked: every read names what it
// reads, and a checkpoint that ends early, holds a non-finite value or a count that is not
// one is refused (std::invalid_argument) before anything is read past its end or cast.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace vd {

class StateReader {
 public:
  explicit StateReader(const std::vector<double>& v) : in_(v.data()), end_(v.data() + v.size()) {}

  std::size_t left() const { return static_cast<std::size_t>(end_ - in_); }

  // a finite number
  double value(const char* what) {
    if (in_ == end_) throw std::invalid_argument(std::string("checkpoint: ends before ") + what + " (truncated or corrupted)");
    const double x = *in_++;
    if (!std::isfinite(x)) throw std::invalid_argument(std::string("checkpoint: ") + what + " is not finite (corrupted)");
    return x;
  }
  // a whole number in [0, max]
  std::uint64_t count(const char* what, double max) {
    const double x = value(what);
    if (!(x >= 0 && x <= max && x == std::floor(x)))
      throw std::invalid_argument(std::string("checkpoint: ") + what + " = " + std::to_string(x) + " is not a count in [0, " +
                                  std::to_string(max) + "] (corrupted)");
    return static_cast<std::uint64_t>(x);
  }

 private:
  const double* in_;
  const double* end_;
};

}  // namespace vd
