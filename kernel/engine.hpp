// The time loop: velocity Verlet for translation and rotation, grain-grain contacts
// from the Verlet list, and the boundaries (walls) a scene declares.
//
// The force evaluation follows LAMMPS `fix nve/sphere` + `pair gran/hertz/history`: forces
// at step n+1 use positions at n+1 and the half-step velocities v^{n+1/2}, which is what
// makes the engine comparable to the paper's runs number for number.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "kernel/contact_history.hpp"
#include "kernel/grains.hpp"
#include "kernel/hertz_mindlin.hpp"
#include "kernel/neighbor_list.hpp"

namespace vd {

// Something outside the grains that pushes on them (walls, the blade). Called once a step,
// after the grain-grain forces, with the state at time t_s.
class Boundary {
 public:
  virtual ~Boundary() = default;
  virtual void add_forces(GrainState& grains, double t_s, double dt_s, std::uint64_t step) = 0;
  // grains were re-sorted: per-grain data kept by the boundary must follow
  virtual void on_permute(const std::vector<std::uint32_t>& /*perm*/) {}
};

struct EngineSettings {
  double dt_s = 1.35e-5;
  Vec3 gravity_m_s2{0, 0, -9.81};
  double skin_m = 0.5e-3;
  int sort_every_builds = 20;  // Morton re-sort every this many list builds; 0 = never
  bool rebuild_every_step = false;  // for tests: the reference against the skin criterion
};

// grain-grain coefficients, per ordered pair of material indices
class CoefficientTable {
 public:
  explicit CoefficientTable(int n_materials = 1) : n_(n_materials), c_(n_materials * n_materials) {}
  void set(int a, int b, const ContactCoefficients& c) { c_[a * n_ + b] = c; c_[b * n_ + a] = c; }
  const ContactCoefficients& get(int a, int b) const { return c_[a * n_ + b]; }
  int materials() const { return n_; }

 private:
  int n_;
  std::vector<ContactCoefficients> c_;
};

struct EngineCounters {
  std::uint64_t list_builds = 0, sorts = 0;
  std::uint64_t pair_contacts_last_step = 0;
};

class Engine {
 public:
  Engine(GrainState grains, CoefficientTable pair_coefficients, EngineSettings settings);

  void add_boundary(std::shared_ptr<Boundary> b) { boundaries_.push_back(std::move(b)); }
  void step();
  void run(std::uint64_t steps) { for (std::uint64_t k = 0; k < steps; ++k) step(); }

  double time_s() const { return static_cast<double>(step_) * settings_.dt_s; }
  std::uint64_t step_index() const { return step_; }
  // a state restored from a file continues its clock
  void set_step_index(std::uint64_t s) { step_ = s; forces_ready_ = false; }
  const EngineSettings& settings() const { return settings_; }
  GrainState& grains() { return grains_; }
  const GrainState& grains() const { return grains_; }
  ContactHistory& pair_history() { return history_; }
  const EngineCounters& counters() const { return counters_; }
  // forces at the current positions and velocities (done lazily before the first step)
  void compute_forces();

 private:
  void rebuild();
  void pair_forces();

  GrainState grains_;
  CoefficientTable coefficients_;
  EngineSettings settings_;
  std::vector<std::shared_ptr<Boundary>> boundaries_;
  NeighborList list_;
  ContactHistory history_;
  EngineCounters counters_;
  std::uint64_t step_ = 0;
  bool forces_ready_ = false;
  bool list_ready_ = false;
};

}  // namespace vd
