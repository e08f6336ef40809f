// The grains a scene starts from when it names them ([grains] initial_csv or initial_state):
// data, read after the scene's configuration and checked against it (the count, and the
// step against the smallest and fastest of them). Nothing here reads the scene file.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "kernel/vec3.hpp"
#include "tools/scene.hpp"

namespace vd {

// one grain as given by a CSV or state file
struct ExplicitGrain {
  Vec3 position, velocity{0, 0, 0}, spin{0, 0, 0};
  double diameter_m = 0;   // 0: the scene's diameter
  double mass_kg = 0;      // 0: from the density
  int material = -1;       // -1: the scene's grain material
};

// the blade's degree of freedom as an initial_state file records it
struct BladeState {
  double theta_rad = 0, omega_rad_s = 0;
};

struct InitialGrains {
  std::vector<ExplicitGrain> grains;  // empty: the scene pours its own
  double time_s = 0;                  // the clock of an initial_state file
  std::optional<BladeState> blade;    // and its blade, when it recorded one (it replaces the scene's initial values)
  SmallestGrain smallest;             // the scene's smallest grain, or a smaller one of these
  double fastest_speed_m_s = 0;       // the fastest of these, its centre's speed plus its surface's
  std::size_t fastest = 0;            // its index in grains
};

// Reads the scene's initial_csv or initial_state (relative to the scene file) and checks the
// grains against the scene; no file named: no grains. Throws SceneError naming the file and
// the item.
InitialGrains read_initial_grains(const Scene& s);

}  // namespace vd
