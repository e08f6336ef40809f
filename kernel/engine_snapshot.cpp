// The engine's exact state for checkpoints: Engine::snapshot() and restore(), and the flat
// form of a contact-history table that the boundaries' checkpoint blocks use.
#include <cmath>
#include <stdexcept>
#include <string>

#include "kernel/engine.hpp"

namespace vd {

namespace {
void put_key(std::vector<double>& out, PairKey k) {
  out.push_back(static_cast<double>(k >> 32));
  out.push_back(static_cast<double>(k & 0xffffffffu));
}
PairKey get_key(StateReader& in) {
  // each half below 2^32 - 1: (2^32 - 1, 2^32 - 1) is the tables' empty slot
  const std::uint64_t hi = in.count("a contact's key", 4294967294.0);
  return hi << 32 | in.count("a contact's key", 4294967294.0);
}
}  // namespace

void save_history(const ContactHistory& h, std::vector<double>& out) {
  const auto entries = h.entries();
  out.push_back(static_cast<double>(entries.size()));
  for (const auto& e : entries) {
    put_key(out, e.key);
    out.insert(out.end(), {e.shear.x, e.shear.y, e.shear.z});
  }
}

void load_history(ContactHistory& h, StateReader& in) {
  h.clear();
  const std::uint64_t n = in.count("the number of contacts", static_cast<double>(in.left() / 5));  // 5 numbers each
  for (std::uint64_t k = 0; k < n; ++k) {
    const PairKey key = get_key(in);
    Vec3& s = h.touch(key, 0);
    s.x = in.value("a contact's shear");
    s.y = in.value("a contact's shear");
    s.z = in.value("a contact's shear");
  }
}

EngineSnapshot Engine::snapshot() {
  if (!forces_ready_) compute_forces();
  rebuild_now();
  const GrainState& g = grains_;
  EngineSnapshot out;
  out.step = step_;
  out.list_builds = counters_.list_builds;
  out.sorts = counters_.sorts;
  out.grains.reserve(g.size() * EngineSnapshot::kGrainColumns.size());
  for (std::size_t id = 0; id < g.size(); ++id) {
    const std::size_t i = g.slot_of_id[id];
    out.grains.insert(out.grains.end(), {g.x[i], g.y[i], g.z[i], g.vx[i], g.vy[i], g.vz[i], g.wx[i], g.wy[i], g.wz[i],
                                         g.fx[i], g.fy[i], g.fz[i], g.tx[i], g.ty[i], g.tz[i], g.excess_fx[i],
                                         g.excess_fy[i], g.excess_fz[i]});
  }
  for (const auto& e : pair_history().entries()) {
    out.contact_keys.push_back(e.key);
    out.contact_shear_m.insert(out.contact_shear_m.end(), {e.shear.x, e.shear.y, e.shear.z});
  }
  for (const auto& b : boundaries_) {
    out.boundaries.push_back({b->state_name(), {}});
    b->save_state(g, out.boundaries.back().values);
  }
  // the cumulative work restarts from one sum in this run and in the one that resumes it,
  // so that both add the same numbers in the same order from here on
  const EnergyLedger total = energy();
  work_before_.contact_work_j = total.contact_work_j;
  work_before_.wall_work_j = total.wall_work_j;
  for (Partition& P : parts_) {
    P.energy.contact_work_j = P.energy.wall_work_j = 0;
    for (EnergyLedger& l : P.boundary_energy) l.contact_work_j = l.wall_work_j = 0;
  }
  out.contact_work_j = work_before_.contact_work_j;
  out.wall_work_j = work_before_.wall_work_j;
  return out;
}

void Engine::restore(const EngineSnapshot& in) {
  GrainState& g = grains_;
  const auto refuse = [](const std::string& what) { throw std::invalid_argument("checkpoint: " + what); };
  constexpr std::size_t kColumns = EngineSnapshot::kGrainColumns.size();
  // every part checked before anything is changed
  for (std::uint64_t c : {in.step, in.list_builds, in.sorts})
    if (c >= (std::uint64_t{1} << 53)) refuse("a counter is " + std::to_string(c) + ", beyond any run (corrupted)");
  if (in.grains.size() != kColumns * g.size())
    refuse("holds " + std::to_string(in.grains.size() / kColumns) + " grains' rows of " + std::to_string(kColumns) +
           " numbers (" + std::to_string(in.grains.size()) + " numbers); this scene has " + std::to_string(g.size()) +
           " grains");
  // a NaN would crash the rebuild's binning; beyond 1e6 m a double resolves a contact's
  // overlap (~1e-6 m) to worse than 1e-4 of itself, and the grid's extent can overflow
  // (and no grain moves 1e6 m/s, which the speed of any impact a step resolves is far below)
  constexpr double kMaxCoordinate = 1e6;
  for (std::size_t k = 0; k < in.grains.size(); ++k) {
    const double v = in.grains[k];
    if (!std::isfinite(v) || (k % kColumns < 6 && std::abs(v) > kMaxCoordinate))
      refuse("grain " + std::to_string(k / kColumns) + ": " + EngineSnapshot::kGrainColumns[k % kColumns] + " = " +
             std::to_string(v) + (std::isfinite(v) ? " is beyond 1e6 (m or m/s)" : " is not finite") + " (corrupted)");
  }
  if (in.contact_shear_m.size() != 3 * in.contact_keys.size())
    refuse(std::to_string(in.contact_keys.size()) + " contacts with " + std::to_string(in.contact_shear_m.size()) +
           " shear components (3 each)");
  for (std::size_t k = 0; k < in.contact_keys.size(); ++k) {
    const std::uint64_t hi = in.contact_keys[k] >> 32, lo = in.contact_keys[k] & 0xffffffffu;  // pair_key's order
    if (!(lo < hi && hi < g.size()))
      refuse("contact " + std::to_string(k) + " joins grains " + std::to_string(lo) + " and " + std::to_string(hi) +
             ": not two grains of this scene's " + std::to_string(g.size()) + " (corrupted)");
    for (int c = 0; c < 3; ++c)
      if (!std::isfinite(in.contact_shear_m[3 * k + c])) refuse("contact " + std::to_string(k) + ": shear not finite");
  }
  if (in.boundaries.size() != boundaries_.size())
    refuse("holds " + std::to_string(in.boundaries.size()) + " boundaries; this scene has " +
           std::to_string(boundaries_.size()));
  for (std::size_t k = 0; k < boundaries_.size(); ++k)
    if (in.boundaries[k].name != boundaries_[k]->state_name())
      refuse("boundary " + std::to_string(k) + " is '" + in.boundaries[k].name + "'; this scene's is '" +
             boundaries_[k]->state_name() + "'");
  if (!std::isfinite(in.contact_work_j) || !std::isfinite(in.wall_work_j)) refuse("the work done is not finite");

  step_ = in.step;
  counters_.list_builds = in.list_builds;
  counters_.sorts = in.sorts;
  for (std::size_t id = 0; id < g.size(); ++id) {
    const std::size_t i = g.slot_of_id[id];
    const double* row = in.grains.data() + kColumns * id;
    std::size_t c = 0;
    for (auto* a : {&g.x, &g.y, &g.z, &g.vx, &g.vy, &g.vz, &g.wx, &g.wy, &g.wz, &g.fx, &g.fy, &g.fz, &g.tx, &g.ty, &g.tz,
                    &g.excess_fx, &g.excess_fy, &g.excess_fz})
      (*a)[i] = row[c++];
  }
  // build_partition() looks in every partition's saved histories
  for (Partition& Q : parts_) Q.pairs.saved().clear();
  for (std::size_t k = 0; k < in.contact_keys.size(); ++k) {
    Vec3& s = parts_[0].pairs.saved().touch(in.contact_keys[k], 0);
    s = {in.contact_shear_m[3 * k], in.contact_shear_m[3 * k + 1], in.contact_shear_m[3 * k + 2]};
  }
  // a boundary's block refused from here on leaves the engine to be discarded, as the runner does
  for (std::size_t k = 0; k < boundaries_.size(); ++k) {
    StateReader r(in.boundaries[k].values);
    boundaries_[k]->load_state(g, r);
    if (r.left() != 0)
      refuse("boundary '" + in.boundaries[k].name + "' holds " + std::to_string(r.left()) + " numbers more than it reads");
  }
  work_before_.contact_work_j = in.contact_work_j;
  work_before_.wall_work_j = in.wall_work_j;
  for (Partition& P : parts_) {
    P.energy.contact_work_j = P.energy.wall_work_j = 0;
    for (EnergyLedger& l : P.boundary_energy) l.contact_work_j = l.wall_work_j = 0;
  }
  // the forces of the checkpoint are those of its step; the lists are rebuilt, sorted, from
  // the loaded histories, as rebuild_now() did in the run that wrote it
  restored_ = true;
  forces_ready_ = true;
  list_ready_ = false;
  const EngineCounters counted = counters_;
  rebuild_now();
  // that rebuild is the checkpoint's own, already counted: the sort cadence continues
  counters_.list_builds = counted.list_builds;
  counters_.sorts = counted.sorts;
}

ContactHistory Engine::pair_history() const {
  ContactHistory out;
  for (const Partition& P : parts_) P.pairs.collect_histories(grains_, out, step_);
  return out;
}

}  // namespace vd
