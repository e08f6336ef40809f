// The time loop: velocity Verlet for translation and rotation, grain-grain contacts from
// the Verlet list, and the boundaries (walls, the blade) a scene declares.
//
// The force evaluation follows LAMMPS `fix nve/sphere` + `pair gran/hertz/history`: forces
// at step n+1 use positions at n+1 and the half-step velocities v^{n+1/2}, which is what
// makes the engine comparable to the paper's runs number for number.
//
// Threads. The grains are split into kPartitions ranges of slots: at each Morton sort, the
// left and the right half of the bed (NeighborList::morton_permutation), which meet on a
// vertical plane placed to give both the same work (a cut by slot count along the plain
// Morton curve, i.e. bottom against top, left the bottom partition with 1.6x the work).
// A partition owns the half-list rows of its grains, their shear
// histories and their forces, and writes nothing else: no two threads ever write the same
// memory. A pair (i, j) of the half list has i in the partition; when j belongs to another,
// its share is left in a list that j's partition adds after the barrier. A grain's force is
// therefore summed in a fixed order (gravity, its partition's pairs in list order, walls,
// then the other partitions' shares in partition order) that depends on the partitions,
// never on the number of threads: 1 and 2 threads give bitwise-identical states.
// One OpenMP region spans a whole run() call with two barriers a step (three more on the
// steps that rebuild the lists): a fork-join region costs ~3.3 us (docs/performance.md), a
// step ~50-100 us of work.
//
// Contact history between rebuilds lives in arrays aligned with the neighbour rows; at each
// rebuild the touching pairs' shears go through a hash table keyed by permanent ids, so they
// survive the new list and the Morton re-sort.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "kernel/contact_history.hpp"
#include "kernel/energy_ledger.hpp"
#include "kernel/engine_snapshot.hpp"
#include "kernel/contact_kernel.hpp"
#include "kernel/gap_buckets.hpp"
#include "kernel/grains.hpp"
#include "kernel/hertz_mindlin.hpp"
#include "kernel/integrator.hpp"
#include "kernel/neighbor_list.hpp"
#include "kernel/pair_partition.hpp"
#include "kernel/state_reader.hpp"

namespace vd {

// The engine refuses to carry on with a state that cannot be physical: an overlap beyond a
// fraction of a radius no Hertz contact of this scene reaches, or a non-finite value.
struct StabilityError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// What a boundary's forces on a partition's grains came to: its contacts' part of the
// partition's energy ledger (EnergyLedger) and the deepest of them.
struct BoundaryReport {
  double contact_work_j = 0;  // this end's half of the step's work, added to the ledger
  double wall_work_j = 0;     // likewise, the moving walls' work on the grains
  double elastic_j = 0;       // stored in its contacts now
  double deepest = 0;         // the deepest contact over its grain's radius (NaN counts as deepest)
  std::uint32_t deepest_slot = 0;
};

// The budget's other half of the last forces, against the half-step velocities
// (Engine::account_previous): their power on the partition's grains, sum F . v_contact_point,
// which the engine takes out of its grains' total to leave the grain-grain contacts', and the
// work the ledger adds.
struct BoundaryWork {
  double power_w = 0;
  double contact_work_j = 0, wall_work_j = 0;
};

// A boundary's own degrees of freedom (the blade's angle), integrated with the grains'
// velocity Verlet on one thread: kick_drift() with the grains' first half kick and drift,
// before the forces at t + dt; finish_step() after all partitions' forces, to collect their
// reactions and apply the second half kick (half_dt_s = 0 when forces are only evaluated).
class DegreesOfFreedom {
 public:
  virtual ~DegreesOfFreedom() = default;
  virtual void kick_drift(double dt_s) = 0;
  virtual void finish_step(double half_dt_s) = 0;
  virtual double kinetic_energy_j() const = 0;
};

// Something outside the grains that pushes on them (walls, the blade). Its candidate lists
// are rebuilt with the neighbour list; rebuild(), add_forces() and account_previous() are
// called once per partition, concurrently, and must write only that partition's data and
// grains.
class Boundary {
 public:
  virtual ~Boundary() = default;
  // serial, before the lists are rebuilt: keep the touching contacts' histories by id
  virtual void save_histories(const GrainState& grains) = 0;
  // serial: grains were re-sorted (new slot s holds old slot perm[s])
  virtual void on_permute(const std::vector<std::uint32_t>& /*perm*/) {}
  // candidates among the partition's grains `owned` until the next rebuild; positions at t_s
  virtual void rebuild(const GrainState& grains, double t_s, double skin_m, int part,
                       const SlotRanges& owned) = 0;
  // forces at t_s on the partition's grains, added into f
  virtual BoundaryReport add_forces(const GrainState& grains, ForceView f, double t_s, const ContactStep& step,
                                    int part) = 0;
  // before the lists are rebuilt; t_mid_s is the half-step time (BoundaryWork)
  virtual BoundaryWork account_previous(const GrainState& grains, double t_mid_s, double dt_s, int part) = 0;
  // Checkpoints: everything the boundary needs to continue exactly (contact histories by
  // grain id, its own degrees of freedom), as flat doubles. load_state() is called before
  // a rebuild; the histories it loads replace those save_histories() would have taken.
  // state_name(): the name of its part in a checkpoint ("walls", "blade"), one per engine.
  virtual const char* state_name() const = 0;
  virtual void save_state(const GrainState& grains, std::vector<double>& out) const = 0;
  virtual void load_state(const GrainState& grains, StateReader& in) = 0;
  // its own degrees of freedom, if it has any
  virtual DegreesOfFreedom* degrees_of_freedom() { return nullptr; }
};

struct EngineSettings {
  double dt_s = 1.35e-5;
  Vec3 gravity_m_s2{0, 0, -9.81};
  double skin_m = 0.5e-3;
  int sort_every_builds = 20;       // Morton re-sort every this many list builds; 0 = never
  bool rebuild_every_step = false;  // for tests: the reference against the skin criterion
  int threads = 1;                  // 1 .. kPartitions
  bool simd = true;                 // the xsimd contact kernel; false: the scalar reference
  Collision collision = Collision::verlet;  // see hertz_mindlin.hpp
  // the stability guard: no Hertz contact here comes near a quarter of a radius (a grain
  // hitting a wall at 1 m/s overlaps it by 5.5 % of its radius, at 6 m/s by 25 %)
  double max_overlap_fraction = 0.25;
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
  std::uint64_t pairs_listed_last_step = 0;  // the resolved scheme lists pairs about to touch too
  std::uint64_t near_refreshes = 0;  // near lists made (Engine::refresh_near), rebuilds included
  std::uint64_t candidates[kPartitions] = {};  // neighbour-list pairs per partition, last build
  std::uint64_t grains[kPartitions] = {};
};

// flat form of a history table, for checkpoints
void save_history(const ContactHistory& h, std::vector<double>& out);
void load_history(ContactHistory& h, StateReader& in);

class Engine {
 public:
  Engine(GrainState grains, CoefficientTable pair_coefficients, EngineSettings settings);

  // before the first step
  void add_boundary(std::shared_ptr<Boundary> b);
  void step() { run(1); }
  void run(std::uint64_t steps);

  double time_s() const { return static_cast<double>(step_) * settings_.dt_s; }
  std::uint64_t step_index() const { return step_; }
  // a state restored from a file continues its clock
  void set_step_index(std::uint64_t s) { step_ = s; forces_ready_ = false; }
  const EngineSettings& settings() const { return settings_; }
  void set_threads(int threads);
  GrainState& grains() { return grains_; }
  const GrainState& grains() const { return grains_; }
  const EngineCounters& counters() const { return counters_; }
  // pair distance tests since the engine was made (a candidate tested in a step counts once)
  std::uint64_t candidate_tests() const {
    std::uint64_t n = 0;
    for (const Partition& P : parts_) n += P.pairs.candidate_tests();
    return n;
  }
  // forces at the current positions and velocities (done lazily before the first step)
  void compute_forces();
  // the touching pairs' shear histories, keyed by id pair and seen from the lower id,
  // marked as seen at the current step
  ContactHistory pair_history() const;
  // the contact energy ledger of all partitions and boundaries (see EnergyLedger)
  EnergyLedger energy() const;
  // kinetic energy of the boundaries' own degrees of freedom (the blade)
  double boundary_kinetic_energy_j() const;
  // the deepest boundary contact of the last force evaluation, over its grain's radius
  double deepest_boundary_overlap() const {
    double d = 0;
    for (const Partition& P : parts_) d = std::max(d, P.boundary_deepest);
    return d;
  }

  // Exact resume. rebuild_now() re-sorts and rebuilds every list at the current step without
  // touching forces or histories; snapshot() calls it, then takes the whole dynamic state
  // (grains by id with their forces, histories, counters, boundaries). A run restored with
  // restore() and one that took the snapshot then continue bit for bit alike: both start
  // from the same sorted rebuild. Call restore() on an engine built for the same scene; it
  // refuses (std::invalid_argument, naming the part) a snapshot that does not fit it.
  void rebuild_now();
  EngineSnapshot snapshot();
  void restore(const EngineSnapshot& snapshot);

 private:
  // aligned to a cache line: each thread writes its partition every step, and a line shared
  // by the two would cross between the cores (~220 ns a trip, docs/performance.md)
  struct alignas(64) Partition {
    PairPartition pairs;  // its grains (pairs.owned) and their pairs
    bool over_budget = false;  // a grain of the partition left its budget at the last drift
    double next_budget_max_m = 0;  // the largest of its grains' next budgets
    std::size_t touching_contacts = 0;  // pairs overlapping at the last evaluation
    EnergyLedger energy;  // of its pairs
    // of its grains' boundary contacts, by boundary; a cache line each, or the two partitions'
    // small blocks could share one
    struct alignas(64) BoundaryLedger : EnergyLedger {};
    std::vector<BoundaryLedger> boundary_energy;
    double boundary_deepest = 0;  // the deepest boundary contact at the last evaluation
    // the guard: what went wrong (empty: nothing) and at which step
    std::string fault;
    std::uint64_t fault_step = 0;
    double max_moved2 = 0;  // largest squared displacement of a grain since the last build
    // the power (W) of the last evaluated forces and torques but gravity on the partition's
    // grains against their half-step velocities (kick_drift; see account_previous)
    double previous_power_w = 0;
  };

  void split_partitions(std::size_t split);
  PairSettings pair_settings() const { return {settings_.dt_s, settings_.skin_m, settings_.collision, settings_.simd}; }
  void save_histories(int p);             // of partition p, before a rebuild
  void prepare_rebuild();                 // serial: the boundaries' histories, maybe sort, bin
  void build_partition(int p, double t_s);
  void rebuild_serial();
  void partition_forces(int p, double t_s, double moved_m, bool refresh_near_list);
  void refresh_near(int p, double moved_m);
  // the budgets a near list made now would give the partition's grains (near_.next_budget_m)
  void next_budgets(int p);
  bool near_lists_outrun() const {
    bool over = false;
    for (const Partition& P : parts_) over = over || P.over_budget;
    return over;
  }
  // bound on the sum of two grains' displacements since the last build
  double moved_since_build() const {
    double m2 = 0;
    for (const Partition& P : parts_) m2 = std::max(m2, P.max_moved2);
    return 2 * std::sqrt(m2);
  }
  void kick_drift(int p, std::uint64_t step);
  void stamp_fault(int p, std::uint64_t step);  // the step of a fault found at it
  void account_previous(int p, double t_mid_s, bool drop_half);
  void throw_if_faulted();
  void count_contacts();  // the counters' contacts of the last step, over the partitions
  void add_shares_and_kick(int p, bool kick);

  GrainState grains_;
  CoefficientArrays coefficients_;
  EngineSettings settings_;
  std::vector<std::shared_ptr<Boundary>> boundaries_;
  std::vector<DegreesOfFreedom*> degrees_of_freedom_;  // the boundaries' that have any, in their order
  NeighborList list_;
  Partition parts_[kPartitions];
  EnergyLedger work_before_;  // cumulative work folded in at the last checkpoint
  EngineCounters counters_;
  ContactStep contact_step_;
  double rebuild_limit2_ = 0;  // squared displacement since the build that triggers the next
  NearBudgets near_;  // per slot (refresh_near)
  std::size_t split_ = 0;  // first slot of partition 1
  std::uint64_t step_ = 0;
  bool forces_ready_ = false;
  bool list_ready_ = false;
  bool restored_ = false;  // the partitions' saved histories were loaded by restore(): keep them
  bool force_sort_ = false;
  bool near_stale_ = false;  // lists were rebuilt outside the time loop: the near lists refer to the old ones
  // a checkpoint's rebuild: the next step drops the budget's half-term of the forces before
  // it (EnergyLedger), as the boundaries' rebuilt lists do
  bool drop_previous_half_ = false;
};

}  // namespace vd
