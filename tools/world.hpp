// From a validated Scene to a running Engine: the container's walls, the grains (poured and
// settled, or explicit), and the state files that let a filled bed be saved and reused.
#pragma once

#include <functional>
#include <memory>
#include <string>

#include "geometry/walls.hpp"
#include "kernel/engine.hpp"
#include "tools/scene.hpp"

namespace vd {

struct World {
  std::unique_ptr<Engine> engine;
  std::shared_ptr<Walls> walls;  // null for an open scene
};

// the container's walls in container frame: side, funnel floor, lid (in this order)
std::vector<WallShape> container_walls(const ContainerDef& c);
inline constexpr std::size_t kLidWall = 2;

// grains of the scene's explicit list, checked for overlaps and for lying inside the
// container; throws SceneError
GrainState explicit_grains(const Scene& s);

enum class WorldMode { kRun, kPour };
// Engine and walls for the scene around the given grains, clock at `t_s`
World make_world(const Scene& s, GrainState grains, double t_s, WorldMode mode = WorldMode::kRun);

// Pours the scene's grains into the open container (lid off, no vibration) on a jittered
// lattice, lets them settle, closes the lid: the bed at rest at t = 0. Throws SceneError if
// the bed does not settle in [fill] settle_max_s or does not fit below the lid.
using ProgressFn = std::function<void(const std::string&)>;
World fill(const Scene& s, const ProgressFn& progress);

// The scene's starting bed: explicit grains if given, else filled
World initial_world(const Scene& s, const ProgressFn& progress);

// writes grains and clock to group `where` of an open HDF5 file; and reads them back
void write_state(std::int64_t h5_parent, const GrainState& g, double t_s, std::uint64_t step);
std::vector<ExplicitGrain> read_state_grains(const std::string& path, double& time_s);

}  // namespace vd
