// From a validated Scene to a running Engine: the container's walls, the blade, the grains
// (poured and settled, or explicit), and the state files that let a filled bed be saved and
// reused.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "geometry/blade.hpp"
#include "geometry/walls.hpp"
#include "kernel/engine.hpp"
#include "tools/initial_grains.hpp"
#include "tools/scene.hpp"

namespace vd {

struct World {
  std::unique_ptr<Engine> engine;
  std::shared_ptr<Walls> walls;  // null for an open scene
  std::shared_ptr<Blade> blade;  // null without a [blade]
};

// the scene's blade shape (lab frame)
BladeShape blade_shape(const BladeDef& b);

// the container's walls in container frame: side, funnel floor, lid (in this order)
std::vector<WallShape> container_walls(const ContainerDef& c);
inline constexpr std::size_t kLidWall = 2;

// the initial file's grains, checked for overlaps and for lying inside the container and
// outside the blade (at the file's angle, else the scene's); throws SceneError
GrainState explicit_grains(const Scene& s, const InitialGrains& initial);

enum class WorldMode { kRun, kPour };
// Engine and walls for the scene around the given grains, clock at `t_s`
World make_world(const Scene& s, GrainState grains, double t_s, WorldMode mode = WorldMode::kRun);

// Pours the scene's grains into the open container (lid off, no vibration) on a jittered
// lattice, around the blade if there is one (it turns freely as they fall on it, as in the
// paper), lets them settle, closes the lid: the bed at rest at t = 0, the blade at the
// angle the pour left it with the scene's initial angular velocity. Throws SceneError if
// the bed does not settle in [fill] settle_max_s or does not fit below the lid.
using ProgressFn = std::function<void(const std::string&)>;
// `stop`, asked every 5 ms of the pour, ends it early with FillStopped (a signal)
using StopFn = std::function<bool()>;
struct FillStopped : std::runtime_error {
  using std::runtime_error::runtime_error;
};
World fill(const Scene& s, const ProgressFn& progress, const StopFn& stop = nullptr);

// The scene's starting bed: the initial file's grains (and blade) if it names one, else filled
World initial_world(const Scene& s, const InitialGrains& initial, const ProgressFn& progress, const StopFn& stop = nullptr);

}  // namespace vd
