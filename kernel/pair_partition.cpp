#include "kernel/pair_partition.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>

namespace vd {

void PairPartition::collect_histories(const GrainState& g, ContactHistory& out, std::uint64_t step) const {
  for (std::size_t k = 0; k < tested_; ++k) {
    if (!touching_[k]) continue;
    const std::uint32_t i = cand_i_[k], j = cand_j_[k];
    const double sign = g.id[i] < g.id[j] ? 1.0 : -1.0;
    out.touch(pair_key(g.id[i], g.id[j]), step) = sign * Vec3{shear_.x[k], shear_.y[k], shear_.z[k]};
  }
}

// Each partition keeps its own pairs' shears across a rebuild, so that the threads save
// them side by side rather than one waiting for the other.
void PairPartition::save_histories(const GrainState& g) {
  saved_.clear();
  collect_histories(g, saved_, 0);
}

// The candidates in the order of their gap at the build (GapBuckets, up to the skin), within
// a bucket in the rows' order: most of a fluidized bed's candidates are a skin apart and stay
// so for most of the list's life.
void PairPartition::order_by_gap(const GrainState& g, double skin_m) {
  const std::size_t nk = rows_.j.size();
  gaps_.set_range(skin_m);
  bucket_.resize(nk);
  for (std::size_t k = 0; k < nk; ++k) {
    const std::uint32_t i = rows_.i[k], j = rows_.j[k];
    const double dx = g.x[i] - g.x[j], dy = g.y[i] - g.y[j], dz = g.z[i] - g.z[j];
    const double d2 = dx * dx + dy * dy + dz * dz, r_sum = g.radius_m[i] + g.radius_m[j];
    bucket_[k] = static_cast<std::uint8_t>(gaps_.bucket(d2 < r_sum * r_sum, std::sqrt(d2) - r_sum));
  }
  const std::vector<std::uint32_t> perm = gaps_.order(bucket_);
  cand_i_.resize(nk);
  cand_j_.resize(nk);
  cand_touch2_m2_.resize(nk);
  for (std::size_t a = 0; a < nk; ++a) {
    const std::uint32_t i = rows_.i[perm[a]], j = rows_.j[perm[a]];
    const double r_sum = g.radius_m[i] + g.radius_m[j];
    cand_i_[a] = i;
    cand_j_[a] = j;
    cand_touch2_m2_[a] = r_sum * r_sum;
  }
}

void PairPartition::build(const GrainState& g, const NeighborList& list, const PairSettings& s, int self,
                          const ContactHistory* const (&saved)[kPartitions]) {
  list.rows(g, s.skin_m, owned, rows_);
  const std::size_t nk = rows_.j.size();
  order_by_gap(g, s.skin_m);
  shear_.assign(nk);
  touching_.assign(nk, 0);
  tested_ = gaps_.touching();
  bool any_saved = false;
  for (const ContactHistory* table : saved) any_saved = any_saved || table->size() > 0;
  if (!any_saved) return;
  for (std::size_t k = 0; k < gaps_.touching(); ++k) {
    const std::uint32_t i = cand_i_[k], j = cand_j_[k];
    const PairKey key = pair_key(g.id[i], g.id[j]);
    const Vec3* found = nullptr;  // its own partition's table first: most pairs stay
    for (int r = 0; r < kPartitions && !found; ++r) found = saved[(self + r) % kPartitions]->find(key);
    if (!found) continue;
    const double sign = g.id[i] < g.id[j] ? 1.0 : -1.0;
    shear_.x[k] = sign * found->x;
    shear_.y[k] = sign * found->y;
    shear_.z[k] = sign * found->z;
    touching_[k] = 1;
  }
}

void PairPartition::refresh_near(const GrainState& g, NearBudgets& near, double closable_m, double reach_m) {
  for (const auto& [i0, i1] : owned)
    for (std::size_t i = i0; i < i1; ++i) {
      near.x[i] = g.x[i]; near.y[i] = g.y[i]; near.z[i] = g.z[i];
      near.budget_m[i] = near.next_budget_m[i];
    }
  const double reach = reach_m;
  const std::size_t nk = gaps_.tested(closable_m);
  candidate_tests_ += nk;
  tested_ = std::max(tested_, nk);
  near_.resize(nk);
  const double* __restrict x = g.x.data(); const double* __restrict y = g.y.data();
  const double* __restrict z = g.z.data(); const double* __restrict radius = g.radius_m.data();
  const double* __restrict budget = near.next_budget_m.data();
  const std::uint32_t* __restrict rows_i = cand_i_.data(); const std::uint32_t* __restrict rows_j = cand_j_.data();
  std::uint32_t* __restrict listed_k = near_.data();
  std::size_t n = 0;
  for (std::size_t k = 0; k < nk; ++k) {
    const std::uint32_t i = rows_i[k], j = rows_j[k];
    const double dx = x[i] - x[j], dy = y[i] - y[j], dz = z[i] - z[j];
    const double within = radius[i] + radius[j] + reach + budget[i] + budget[j];
    const bool listed = dx * dx + dy * dy + dz * dz < within * within;
    listed_k[n] = static_cast<std::uint32_t>(k);
    n += listed;
    if (!listed && touching_[k]) {  // it separated at this step: as in the step's test
      shear_.x[k] = shear_.y[k] = shear_.z[k] = 0;
      shear_.a_other[k] = std::numeric_limits<double>::quiet_NaN();
      touching_[k] = 0;
    }
  }
  near_.resize(n);
}

PairReport PairPartition::add_forces(const GrainState& g, const ForceView& f, const CoefficientArrays& coefficients,
                                     const PairSettings& s, const ContactStep& step, int self, std::size_t split) {
  const bool resolved = s.collision == Collision::resolved;
  ContactList& c = contacts_;
  const std::uint32_t* __restrict near = near_.data();
  const std::size_t nn = near_.size();
  candidate_tests_ += nn;
  c.reserve(cand_i_.size() + simd_width(s.collision));
  const int m = coefficients.materials;
  const double* __restrict x = g.x.data(); const double* __restrict y = g.y.data();
  const double* __restrict z = g.z.data(); const double* __restrict radius = g.radius_m.data();
  const std::int32_t* __restrict material = g.material.data();
  const std::uint32_t* __restrict rows_j = cand_j_.data();
  std::uint8_t* __restrict touching = touching_.data();
  double* __restrict sx = shear_.x.data(); double* __restrict sy = shear_.y.data();
  double* __restrict sz = shear_.z.data();
  double* __restrict a_other = shear_.a_other.data();
  std::int64_t* __restrict ci = c.i.data(); std::int64_t* __restrict cj = c.j.data();
  std::int64_t* __restrict ck = c.k.data(); std::int64_t* __restrict cm = c.m.data();
  std::size_t n = 0;
  const double reach = step.reach_m;  // 0 for Verlet: touching pairs only
  const double* __restrict vx = g.vx.data(); const double* __restrict vy = g.vy.data();
  const double* __restrict vz = g.vz.data();
  // candidate test; a pair that stopped touching loses its history (LAMMPS: history dies
  // at separation). Without branches on `touch` (7 % of the tests touch, in runs the
  // predictor misses), each test writes its k to the list and only a touch keeps it.
  const std::uint32_t* __restrict rows_i = cand_i_.data();
  const double* __restrict touch2 = cand_touch2_m2_.data();
  // Verlet's loop without the relative speed's loads, which only the resolved scheme's pairs
  // apart need
  const auto test_candidates = [&](auto within_reach) {
    for (std::size_t q = 0; q < nn; ++q) {
      const std::uint32_t k = near[q], i = rows_i[k], j = rows_j[k];
      const double dx = x[i] - x[j], dy = y[i] - y[j], dz = z[i] - z[j];
      const double d2 = dx * dx + dy * dy + dz * dz;
      bool touch;
      if constexpr (within_reach) {  // resolved: touching, or apart at the sample but closing within the step
        const double dvx = vx[i] - vx[j], dvy = vy[i] - vy[j], dvz = vz[i] - vz[j];
        touch = step.pair_takes_part(d2, radius[i] + radius[j], dvx * dvx + dvy * dvy + dvz * dvz);
      } else {
        touch = d2 < touch2[k];
      }
      ck[n] = static_cast<std::int64_t>(k);
      n += touch;
      if (touching[k] > touch) {
        sx[k] = sy[k] = sz[k] = 0;
        if constexpr (within_reach) a_other[k] = std::numeric_limits<double>::quiet_NaN();
      }
      touching[k] = touch;
    }
  };
  if (reach > 0) test_candidates(std::true_type{});
  else test_candidates(std::false_type{});
  for (std::size_t q = 0; q < n; ++q) {
    const std::uint32_t i = rows_i[ck[q]], j = rows_j[ck[q]];
    ci[q] = i; cj[q] = j; cm[q] = material[i] * m + material[j];
  }
  c.count = n;
  const std::size_t width = s.simd ? simd_width(s.collision) : 1;
  c.pad(width);
  if (s.simd) contact_forces_simd(g, coefficients, s.dt_s, c, shear_, s.collision);
  else contact_forces_scalar(g, coefficients, s.dt_s, c, shear_, s.collision);
  shares_.clear();
  const double dt = s.dt_s;
  double contact_work = 0, elastic = 0, deepest = 0;
  std::size_t deepest_q = 0, overlapping = 0;
  for (std::size_t q = 0; q < c.count; ++q) {
    const auto i = c.i[q], j = c.j[q];
    const double ri = radius[i];
    {  // energy ledger and stability guard
      const double xi = c.overlap[q];
      overlapping += xi > 0;  // the resolved scheme lists pairs about to touch too
      contact_work += 0.5 * dt * c.power[q];  // this end's half, see EnergyLedger
      elastic += c.elastic[q];
      const double depth = xi / std::min(ri, radius[j]);
      if (!(depth <= deepest)) { deepest = depth; deepest_q = q; }  // NaN counts as deepest
    }
    f.fx[i] += c.fx[q]; f.fy[i] += c.fy[q]; f.fz[i] += c.fz[q];
    f.tx[i] -= ri * c.ux[q]; f.ty[i] -= ri * c.uy[q]; f.tz[i] -= ri * c.uz[q];
    const Vec3 nrm = resolved ? Vec3{c.nx[q], c.ny[q], c.nz[q]} : Vec3{0, 0, 0};  // the excess's direction
    if (resolved) f.add_excess(i, c.excess[q], nrm);
    if (owner_of(static_cast<std::size_t>(j), split) != self) {  // j belongs to another partition: its share waits
      const double rj = radius[j], e = resolved ? -c.excess[q] : 0.0;
      shares_.push_back({static_cast<std::uint32_t>(j),
                         {-c.fx[q], -c.fy[q], -c.fz[q]},
                         {-(rj * c.ux[q]), -(rj * c.uy[q]), -(rj * c.uz[q])},
                         {e * nrm.x, e * nrm.y, e * nrm.z}});
      continue;
    }
    const double rj = radius[j];
    f.fx[j] -= c.fx[q]; f.fy[j] -= c.fy[q]; f.fz[j] -= c.fz[q];
    f.tx[j] -= rj * c.ux[q]; f.ty[j] -= rj * c.uy[q]; f.tz[j] -= rj * c.uz[q];
    if (resolved) f.add_excess(j, -c.excess[q], nrm);
  }
  PairReport r;
  r.contact_work_j = contact_work;
  r.elastic_j = elastic;
  r.overlapping = overlapping;
  r.deepest = deepest;
  if (c.count > 0) {
    r.deepest_i = static_cast<std::uint32_t>(c.i[deepest_q]);
    r.deepest_j = static_cast<std::uint32_t>(c.j[deepest_q]);
  }
  return r;
}

void PairPartition::add_shares_to(GrainState& g, int owner, std::size_t split, bool resolved) const {
  for (const Share& s : shares_) {
    if (owner_of(s.j, split) != owner) continue;
    const std::uint32_t j = s.j;
    g.fx[j] += s.force[0]; g.fy[j] += s.force[1]; g.fz[j] += s.force[2];
    g.tx[j] += s.torque[0]; g.ty[j] += s.torque[1]; g.tz[j] += s.torque[2];
    if (resolved) {
      g.excess_fx[j] += s.excess[0]; g.excess_fy[j] += s.excess[1]; g.excess_fz[j] += s.excess[2];
    }
  }
}

}  // namespace vd
