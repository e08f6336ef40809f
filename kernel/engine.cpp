#include "kernel/engine.hpp"

#include <omp.h>

#include "kernel/spin_barrier.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>

namespace vd {

Engine::Engine(GrainState grains, CoefficientTable table, EngineSettings settings)
    : grains_(std::move(grains)), settings_(settings) {
  const int m = table.materials();
  coefficients_.materials = m;
  for (int a = 0; a < m; ++a)
    for (int b = 0; b < m; ++b) {
      const ContactCoefficients& c = table.get(a, b);
      coefficients_.kn.push_back(c.kn_pa);
      coefficients_.kt.push_back(c.kt_pa);
      coefficients_.gamma_n.push_back(c.gamma_n);
      coefficients_.gamma_t.push_back(c.gamma_t);
      coefficients_.mu.push_back(c.mu);
    }
  set_threads(settings.threads);
  for (auto* a : {&near_.x, &near_.y, &near_.z, &near_.budget_m, &near_.next_budget_m}) a->assign(grains_.size(), 0.0);
  contact_step_ = {settings_.dt_s, settings_.collision, 0.0};
  rebuild_limit2_ = 0.25 * settings_.skin_m * settings_.skin_m;
}

void Engine::add_boundary(std::shared_ptr<Boundary> b) {
  if (DegreesOfFreedom* d = b->degrees_of_freedom()) degrees_of_freedom_.push_back(d);
  boundaries_.push_back(std::move(b));
  for (Partition& P : parts_) P.boundary_energy.resize(boundaries_.size());
  list_ready_ = forces_ready_ = false;
}

void Engine::set_threads(int threads) {
  if (threads < 1 || threads > kPartitions)
    throw std::invalid_argument("Engine: threads = " + std::to_string(threads) + ": must be in [1, " +
                                std::to_string(kPartitions) + "]");
  settings_.threads = threads;
}

void Engine::split_partitions(std::size_t split) {
  static_assert(kPartitions == 2, "owner_of() and the split assume two partitions");
  const std::size_t n = grains_.size();
  // at a cache-line boundary of the per-grain arrays: a line written by both threads would
  // travel between the cores at every step (~220 ns a trip, docs/performance.md), and the loops of
  // partition 1 start aligned
  constexpr std::size_t kLine = kAlignBytes / sizeof(double);
  split_ = std::min(n, (split + kLine / 2) / kLine * kLine);
  parts_[0].pairs.owned = {{0, split_}};
  parts_[1].pairs.owned = {{split_, n}};
  counters_.grains[0] = split_;
  counters_.grains[1] = n - split_;
}

void Engine::prepare_rebuild() {
  GrainState& g = grains_;
  if (!restored_)
    for (auto& b : boundaries_) b->save_histories(g);
  restored_ = false;
  if (settings_.collision == Collision::resolved) {
    // Pairs apart at the sample take part in the resolved force if they can close the gap
    // within the step (partition_forces, per pair: gap < |v_i - v_j| dt); `reach` bounds
    // that gap for all: no pair closes faster than twice the fastest grain, or a grain and
    // a wall faster than the grain plus ~0.3 m/s (the paper's walls), and the margin 1.5
    // covers grains sped up before the next rebuild (a miss only falls back to Verlet's
    // sampling for that onset). The skin must still hold every pair that can come within
    // reach, so the rebuild triggers earlier; reach is capped at a tenth of the skin, or the
    // few fastest grains of a vibrated bed would double the rebuilds at 2 dt (measured:
    // -35 % throughput). Faster pairs start their impact with Verlet's onset.
    double v2_max = 0;
    for (std::size_t i = 0; i < g.size(); ++i)
      v2_max = std::max(v2_max, g.vx[i] * g.vx[i] + g.vy[i] * g.vy[i] + g.vz[i] * g.vz[i]);
    const double reach = 1.5 * settings_.dt_s * std::max(2 * std::sqrt(v2_max), 0.5);
    contact_step_.reach_m = std::min(reach, 0.1 * settings_.skin_m);
    const double limit = 0.5 * (settings_.skin_m - contact_step_.reach_m);
    rebuild_limit2_ = limit * limit;
  }
  const bool sort = force_sort_ || (settings_.sort_every_builds > 0 && counters_.list_builds % settings_.sort_every_builds == 0);
  force_sort_ = false;
  if (sort) {
    // The halves are cut at equal work, not at the grid's middle (which leaves one thread
    // waiting at the barrier): a grain's integration, walls and gravity cost about as much as
    // 20 of its scanned neighbours (docs/performance.md, the bed's work per step).
    constexpr double kGrainWork = 20;
    const auto perm = list_.morton_permutation(g, settings_.skin_m, kGrainWork);
    g.permute(perm);
    split_partitions(list_.left_half());  // the partitions meet where the halves do
    for (auto& b : boundaries_) b->on_permute(perm);
    ++counters_.sorts;
  }
  list_.bin(g, settings_.skin_m);
  if (!list_ready_ && counters_.sorts == 0) split_partitions(g.size() / 2);  // never sorted
  // the near lists are made again at this step, from budgets of the grains now in each slot
  for (int p = 0; p < kPartitions; ++p) next_budgets(p);
  ++counters_.list_builds;
  list_ready_ = true;
}

// Each partition keeps its own pairs' shears across a rebuild (PairPartition::build looks a
// pair up in every partition's, as a sort moves the split).
void Engine::save_histories(int p) {
  if (restored_) return;
  parts_[p].pairs.save_histories(grains_);
}

void Engine::build_partition(int p, double t_s) {
  GrainState& g = grains_;
  Partition& P = parts_[p];
  const ContactHistory* saved[kPartitions];
  for (int r = 0; r < kPartitions; ++r) saved[r] = &parts_[r].pairs.saved_histories();
  P.pairs.build(g, list_, pair_settings(), p, saved);
  counters_.candidates[p] = P.pairs.candidates();
  for (const auto& [i0, i1] : P.pairs.owned)
    for (std::size_t i = i0; i < i1; ++i) {
      g.x_built[i] = g.x[i]; g.y_built[i] = g.y[i]; g.z_built[i] = g.z[i];
    }
  P.max_moved2 = 0;
  for (auto& b : boundaries_) b->rebuild(g, t_s, settings_.skin_m, p, P.pairs.owned);
}

// The near list. Most candidates of a fluidized bed are far from touching, yet the gap
// buckets test them at every step once the fastest grain has moved as far (3.2 tests a grain
// and step at N = 2600, 0.26 touching). So every few steps the candidates that can touch
// soon are listed, and only they are tested: each grain gets a budget, the distance it may
// move from where it is, of kNearHorizonSteps steps at its own speed plus a margin for what
// its contacts and gravity add (near_budget_m, integrator.hpp), and the list holds every pair whose gap is below the sum of
// the two budgets (plus the resolved scheme's reach). A pair left out cannot touch while both
// of its grains stay within their budgets; kick_drift() checks that every step, and the
// lists are made again as soon as one grain leaves its budget. The step's contacts are
// therefore the same, in the same order, as testing every candidate: the trajectories are
// bitwise those of the full test.
namespace {
// listing a pair a nanometre early makes the test's rounding irrelevant
constexpr double kNearSlack_m = 1e-9;
}  // namespace

void Engine::next_budgets(int p) {
  const GrainState& g = grains_;
  double budget_max = 0;
  for (const auto& [i0, i1] : parts_[p].pairs.owned)
    for (std::size_t i = i0; i < i1; ++i) {
      near_.next_budget_m[i] = near_budget_m(g.vx[i] * g.vx[i] + g.vy[i] * g.vy[i] + g.vz[i] * g.vz[i], settings_.dt_s);
      budget_max = std::max(budget_max, near_.next_budget_m[i]);
    }
  parts_[p].next_budget_max_m = budget_max;
}

// the near list of partition p from the candidates whose gap at the build can have closed
// within moved_m plus reach plus two budgets; every partition refreshes at the same step
void Engine::refresh_near(int p, double moved_m) {
  double budget_max = 0;
  for (const Partition& Q : parts_) budget_max = std::max(budget_max, Q.next_budget_max_m);
  const double reach = contact_step_.reach_m + kNearSlack_m;
  parts_[p].pairs.refresh_near(grains_, near_, moved_m + reach + 2 * budget_max, reach);
}

void Engine::partition_forces(int p, double t_s, double moved_m, bool refresh_near_list) {
  GrainState& g = grains_;
  Partition& P = parts_[p];
  const ForceView f{g.fx.data(),        g.fy.data(),        g.fz.data(),       g.tx.data(), g.ty.data(),
                    g.tz.data(),        g.excess_fx.data(), g.excess_fy.data(), g.excess_fz.data()};
  const bool resolved = settings_.collision == Collision::resolved;
  {
    const Vec3 grav = settings_.gravity_m_s2;
    const double* __restrict mass = g.mass_kg.data();
    double* __restrict fx = f.fx; double* __restrict fy = f.fy; double* __restrict fz = f.fz;
    double* __restrict tx = f.tx; double* __restrict ty = f.ty; double* __restrict tz = f.tz;
    for (const auto& range : P.pairs.owned) {
      const std::size_t i0 = range.first, i1 = range.second;  // not bindings: clang 14 cannot use them in omp simd
#pragma omp simd
      for (std::size_t i = i0; i < i1; ++i) {
        fx[i] = mass[i] * grav.x; fy[i] = mass[i] * grav.y; fz[i] = mass[i] * grav.z;
        tx[i] = 0; ty[i] = 0; tz[i] = 0;
      }
      if (resolved)
        for (std::size_t i = i0; i < i1; ++i) f.excess_fx[i] = f.excess_fy[i] = f.excess_fz[i] = 0;
    }
  }
  if (refresh_near_list) refresh_near(p, moved_m);
  const PairReport r = P.pairs.add_forces(g, f, coefficients_, pair_settings(), contact_step_, p, split_);
  P.energy.contact_work_j += r.contact_work_j;
  P.energy.elastic_j = r.elastic_j;
  P.touching_contacts = r.overlapping;
  if (!(r.deepest <= settings_.max_overlap_fraction) && P.fault.empty())
    P.fault = "grains " + std::to_string(g.id[r.deepest_i] + 1) + " and " + std::to_string(g.id[r.deepest_j] + 1) +
              " overlap by " + std::to_string(100 * r.deepest) + " % of a radius";
  ContactStep step = contact_step_;
  step.grain_moved_m = 0.5 * moved_m;
  P.boundary_deepest = 0;
  for (std::size_t k = 0; k < boundaries_.size(); ++k) {
    const BoundaryReport b = boundaries_[k]->add_forces(g, f, t_s, step, p);
    EnergyLedger& ledger = P.boundary_energy[k];
    ledger.contact_work_j += b.contact_work_j;
    ledger.wall_work_j += b.wall_work_j;
    ledger.elastic_j = b.elastic_j;
    P.boundary_deepest = std::max(P.boundary_deepest, b.deepest);
    if (!(b.deepest <= settings_.max_overlap_fraction) && P.fault.empty())
      P.fault = "grain " + std::to_string(g.id[b.deepest_slot] + 1) + " overlaps a wall or the blade by " +
                std::to_string(100 * b.deepest) + " % of its radius";
  }
}

// The other half of the last step's contact forces in the budget: against the half-step
// velocities, at their own normals (EnergyLedger); before any rebuild re-sorts the slots.
// The grain-grain contacts' power on the relative motion, sum F . g over the pairs, is the
// power of their forces and torques on the grains, F . v + T . w over the grains (with g the
// contact point's relative velocity and T = -R n x F_t). So it is what is left of the
// grains' whole power (kick_drift, in its vectorized loop, cheaper than a loop over the
// contacts gathering 14 values each) once gravity's and the boundaries' are taken out.
void Engine::account_previous(int p, double t_mid_s, bool drop_half) {
  const GrainState& g = grains_;
  Partition& P = parts_[p];
  double boundaries_w = 0;
  for (std::size_t k = 0; k < boundaries_.size(); ++k) {
    const BoundaryWork w = boundaries_[k]->account_previous(g, t_mid_s, settings_.dt_s, p);
    boundaries_w += w.power_w;
    P.boundary_energy[k].contact_work_j += w.contact_work_j;
    P.boundary_energy[k].wall_work_j += w.wall_work_j;
  }
  if (!drop_half) P.energy.contact_work_j += 0.5 * settings_.dt_s * (P.previous_power_w - boundaries_w);
}

void Engine::stamp_fault(int p, std::uint64_t step) {
  Partition& P = parts_[p];
  if (!P.fault.empty() && P.fault_step == 0) P.fault_step = step;
}

void Engine::add_shares_and_kick(int p, bool kick) {
  GrainState& g = grains_;
  const Partition& P = parts_[p];
  for (int r = 0; r < kPartitions; ++r)  // the other partitions' shares, in their order
    if (r != p) parts_[r].pairs.add_shares_to(g, p, split_, settings_.collision == Collision::resolved);
  if (kick) half_kick(g, P.pairs.owned, settings_.dt_s);
}

void Engine::kick_drift(int p, std::uint64_t step) {
  Partition& P = parts_[p];
  const DriftReport r = vd::kick_drift(grains_, P.pairs.owned, settings_.dt_s, settings_.gravity_m_s2,
                                       settings_.collision == Collision::resolved, near_);
  P.max_moved2 = std::max(P.max_moved2, r.moved2_m2);
  P.previous_power_w = r.power_w;
  P.over_budget = r.over_budget;
  P.next_budget_max_m = r.next_budget_max_m;
  if (!r.finite && P.fault.empty()) {
    if (r.non_finite_slot >= 0)
      P.fault = "grain " + std::to_string(grains_.id[static_cast<std::size_t>(r.non_finite_slot)] + 1) +
                " has a non-finite position or velocity";
    P.fault_step = step;
  }
}

void Engine::compute_forces() {
  const double t = time_s();
  if (!list_ready_) rebuild_serial();
  for (int p = 0; p < kPartitions; ++p) next_budgets(p);
  ++counters_.near_refreshes;
  near_stale_ = drop_previous_half_ = false;
  for (int p = 0; p < kPartitions; ++p) {
    partition_forces(p, t, moved_since_build(), true);
    stamp_fault(p, step_);
  }
  for (int p = 0; p < kPartitions; ++p) add_shares_and_kick(p, false);
  for (DegreesOfFreedom* d : degrees_of_freedom_) d->finish_step(0.0);
  count_contacts();
  forces_ready_ = true;
  throw_if_faulted();
}

void Engine::run(std::uint64_t steps) {
  if (steps == 0) return;
  if (!forces_ready_) compute_forces();
  const std::uint64_t step0 = step_;
  const double dt = settings_.dt_s;
  const int threads = settings_.threads;
  SpinBarrier<kPartitions> barrier(threads);
  const bool near_stale = near_stale_, drop_previous_half = drop_previous_half_;
  near_stale_ = drop_previous_half_ = false;
#pragma omp parallel num_threads(threads) if (threads > 1)
  {
    const int tid = omp_get_thread_num(), stride = omp_get_num_threads();
    for (std::uint64_t s = 1; s <= steps; ++s) {
      const double t = static_cast<double>(step0 + s) * dt;
      for (int p = tid; p < kPartitions; p += stride) kick_drift(p, step0 + s);
      if (tid == 0)
        for (DegreesOfFreedom* d : degrees_of_freedom_) d->kick_drift(dt);
      if (stride > 1) barrier.wait(tid);
      for (int p = tid; p < kPartitions; p += stride) account_previous(p, t - 0.5 * dt, s == 1 && drop_previous_half);
      // every thread reaches the same decision from the partitions' displacements
      bool rebuild = settings_.rebuild_every_step;
      for (const Partition& P : parts_) rebuild = rebuild || P.max_moved2 > rebuild_limit2_;
      const double moved_m = rebuild ? 0.0 : moved_since_build();
      const bool refresh_near_lists = (s == 1 && near_stale) || rebuild || near_lists_outrun();
      if (refresh_near_lists && tid == 0) ++counters_.near_refreshes;
      if (rebuild) {
        for (int p = tid; p < kPartitions; p += stride) save_histories(p);
        if (stride > 1) barrier.wait(tid);
#pragma omp single
        prepare_rebuild();
        for (int p = tid; p < kPartitions; p += stride) build_partition(p, t);
      }
      for (int p = tid; p < kPartitions; p += stride) {
        partition_forces(p, t, moved_m, refresh_near_lists);
        stamp_fault(p, step0 + s);
      }
      if (stride > 1) barrier.wait(tid);
      // every thread sees the same faults after the barrier, and stops at the same step
      bool fault = false;
      for (const Partition& P : parts_) fault = fault || !P.fault.empty();
      if (fault) break;
      for (int p = tid; p < kPartitions; p += stride) add_shares_and_kick(p, true);
      if (tid == 0)
        for (DegreesOfFreedom* d : degrees_of_freedom_) d->finish_step(0.5 * dt);
    }
  }
  step_ = step0 + steps;
  count_contacts();
  throw_if_faulted();
}

void Engine::count_contacts() {
  counters_.pair_contacts_last_step = counters_.pairs_listed_last_step = 0;
  for (const Partition& P : parts_) {
    counters_.pair_contacts_last_step += P.touching_contacts;
    counters_.pairs_listed_last_step += P.pairs.listed();
  }
}

void Engine::throw_if_faulted() {
  for (Partition& P : parts_) {
    if (P.fault.empty()) continue;
    step_ = P.fault_step;  // the state is that of the faulty step's force evaluation
    const std::string what = P.fault + " at step " + std::to_string(P.fault_step) + " (t = " +
                             std::to_string(time_s()) + " s): the time step is likely too large for the contact "
                             "stiffness at these speeds, or a grain was launched through a wall";
    for (Partition& Q : parts_) {
      Q.fault.clear();
      Q.fault_step = 0;
    }
    throw StabilityError(what);
  }
}

EnergyLedger Engine::energy() const {
  EnergyLedger sum = work_before_;
  for (const Partition& P : parts_) sum.add(P.energy);
  for (std::size_t k = 0; k < boundaries_.size(); ++k)
    for (const Partition& P : parts_) sum.add(P.boundary_energy[k]);
  return sum;
}

double Engine::boundary_kinetic_energy_j() const {
  double e = 0;
  for (const DegreesOfFreedom* d : degrees_of_freedom_) e += d->kinetic_energy_j();
  return e;
}

void Engine::rebuild_now() {
  drop_previous_half_ = true;  // see EnergyLedger: the checkpoint's half-term
  force_sort_ = true;
  rebuild_serial();
}

// a rebuild outside the time loop, on one thread (the loop does its parts on both)
void Engine::rebuild_serial() {
  for (int p = 0; p < kPartitions; ++p) save_histories(p);
  prepare_rebuild();
  for (int p = 0; p < kPartitions; ++p) build_partition(p, time_s());
  near_stale_ = true;
}

}  // namespace vd
