// `vibrodem summary DIR`: one row per finished point of a sweep (DIR/summary.csv) and each
// point's curves, thinned (DIR/summary.h5), read back from the points' H5MD outputs.
#pragma once

#include <functional>
#include <string>

namespace vd {

// Returns 0; throws on a directory that is not a sweep. Points not done are listed as such.
int write_summary(const std::string& dir, const std::function<void(const std::string&)>& say);

}  // namespace vd
