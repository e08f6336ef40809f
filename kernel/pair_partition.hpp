// One partition's grain-grain pairs (the engine's threads, engine.hpp): the half-list rows of
// its grains as candidates in the order of their gap, the near list of those that can touch
// soon, the step's candidate test, the contact list and its forces, and the shares of the
// pairs whose other grain another partition owns. Its methods write only the partition's own
// data and its own grains' forces; the shares wait for the owner's thread.
#pragma once

#include <cstdint>
#include <vector>

#include "kernel/contact_history.hpp"
#include "kernel/contact_kernel.hpp"
#include "kernel/gap_buckets.hpp"
#include "kernel/grains.hpp"
#include "kernel/hertz_mindlin.hpp"
#include "kernel/integrator.hpp"
#include "kernel/neighbor_list.hpp"

namespace vd {

// the engine's threads split the grains into this many partitions of slots (engine.hpp)
inline constexpr int kPartitions = 2;

// the partition that owns a slot, with partition 1 from slot `split` on
inline int owner_of(std::size_t slot, std::size_t split) { return slot < split ? 0 : 1; }

// where a partition's forces go: the grains' own force and torque arrays, and for the
// resolved scheme the excess of its normal forces over their elastic parts (GrainState)
struct ForceView {
  double *fx, *fy, *fz, *tx, *ty, *tz;
  double *excess_fx, *excess_fy, *excess_fz;
  // adds a resolved contact's excess along n to grain i (sign -1 for the other body)
  void add_excess(std::size_t i, double excess_n, const Vec3& n) const {
    excess_fx[i] += excess_n * n.x; excess_fy[i] += excess_n * n.y; excess_fz[i] += excess_n * n.z;
  }
};

// how the partition's contacts are computed, the same for all partitions
struct PairSettings {
  double dt_s = 0;
  double skin_m = 0;
  Collision collision = Collision::verlet;
  bool simd = true;
};

// what a force evaluation found among the partition's pairs
struct PairReport {
  double contact_work_j = 0;    // this end's half of the step's contact work (EnergyLedger)
  double elastic_j = 0;         // the contacts' elastic energy now
  std::size_t overlapping = 0;  // pairs that overlap (the resolved scheme lists pairs about to touch too)
  double deepest = 0;           // the deepest overlap over the smaller radius (NaN counts as deepest)
  std::uint32_t deepest_i = 0, deepest_j = 0;  // its grains' slots
};

class PairPartition {
 public:
  SlotRanges owned;  // the partition's grains

  // the touching pairs' shears into `out`, keyed by id pair, as seen from the lower id
  void collect_histories(const GrainState& g, ContactHistory& out, std::uint64_t step) const;
  // before a rebuild: this partition's touching pairs' shears, kept by id (saved())
  void save_histories(const GrainState& g);
  ContactHistory& saved() { return saved_; }
  const ContactHistory& saved_histories() const { return saved_; }
  // the rows of its grains from `list`, ordered by gap, each touching pair's shear looked up
  // in every partition's saved histories (`saved`, by partition; its own first: a sort moves
  // the split)
  void build(const GrainState& g, const NeighborList& list, const PairSettings& s, int self,
             const ContactHistory* const (&saved)[kPartitions]);
  // the near list: the candidates whose gap at the build can have closed by `closable_m`,
  // and among them those within reach plus the two grains' next budgets, which become their
  // budgets from the positions now (near, over the partition's grains)
  void refresh_near(const GrainState& g, NearBudgets& near, double closable_m, double reach_m);
  // the step's candidate test over the near list and the contacts' forces, added into f for
  // the partition's grains and into shares() for the others'
  PairReport add_forces(const GrainState& g, const ForceView& f, const CoefficientArrays& coefficients,
                        const PairSettings& s, const ContactStep& step, int self, std::size_t split);
  // the shares of this partition's pairs for the grains of partition `owner`, added into g
  void add_shares_to(GrainState& g, int owner, std::size_t split, bool resolved) const;

  std::size_t candidates() const { return cand_i_.size(); }
  std::size_t listed() const { return contacts_.count; }  // contacts of the last evaluation
  std::uint64_t candidate_tests() const { return candidate_tests_; }

 private:
  struct Share {
    std::uint32_t j;
    double force[3], torque[3], excess[3];
  };
  void order_by_gap(const GrainState& g, double skin_m);

  PairRows rows_;  // of the last build, in the rows' order
  // the candidates (i, j) in the order of their gap at the build, and the square of their
  // radii's sum (m^2): the step's test then loads no radius
  std::vector<std::uint32_t> cand_i_, cand_j_;
  std::vector<double> cand_touch2_m2_;
  GapBuckets gaps_;
  std::vector<std::uint8_t> bucket_;  // scratch
  ShearArrays shear_;
  std::vector<std::uint8_t> touching_;  // per candidate, at the last force evaluation
  std::size_t tested_ = 0;  // candidates tested since the build: only these can touch
  // the candidates, ascending, that can touch before one of their grains leaves its budget
  std::vector<std::uint32_t> near_;
  ContactHistory saved_;  // the touching pairs' shears in transit across a rebuild
  ContactList contacts_;
  // what the contacts whose j lies in another partition add to j, packed for the thread
  // that owns j: read from the contact list, they pulled up to 7 lines each across cores
  std::vector<Share> shares_;
  std::uint64_t candidate_tests_ = 0;
};

}  // namespace vd
