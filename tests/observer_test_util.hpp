// Shared by the observer tests.
#pragma once

#include <cstdio>
#include <string>

namespace vd {

// for RecordProperty: errors near 1e-15 need an exponent
inline std::string sci(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3e", v);
  return b;
}

}  // namespace vd
