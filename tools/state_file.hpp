// State files: a bed's grains, clock and blade as `fill` and `run` write them (group /state of
// an HDF5 file) and as [grains] initial_state reads them back. The one place that knows the
// layout; docs/output.md describes it.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "geometry/blade.hpp"
#include "kernel/grains.hpp"
#include "tools/initial_grains.hpp"

namespace vd {

// writes grains, clock and, given a blade, its angle and angular velocity (group
// state/blade) to group `state` of an open HDF5 file; and reads them back (the blade's
// into *blade when the file has one). Materials are stored by name and matched by name
// against the reading scene's; every dataset's shape and value is checked before use.
void write_state(std::int64_t h5_parent, const GrainState& g, double t_s, std::uint64_t step,
                 const std::vector<std::string>& material_names, const Blade* blade = nullptr);
std::vector<ExplicitGrain> read_state_grains(const std::string& path, const std::vector<std::string>& scene_materials,
                                             double& time_s, std::optional<BladeState>* blade = nullptr);

}  // namespace vd
