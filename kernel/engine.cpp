#include "kernel/engine.hpp"

namespace vd {

Engine::Engine(GrainState grains, CoefficientTable pair_coefficients, EngineSettings settings)
    : grains_(std::move(grains)), coefficients_(std::move(pair_coefficients)), settings_(settings),
      history_(2 * grains_.size()) {}

void Engine::rebuild() {
  const bool sort = settings_.sort_every_builds > 0 &&
                    counters_.list_builds % settings_.sort_every_builds == 0;
  if (sort) {
    const auto perm = list_.morton_permutation(grains_, settings_.skin_m);
    grains_.permute(perm);
    for (auto& b : boundaries_) b->on_permute(perm);
    ++counters_.sorts;
  }
  list_.build(grains_, settings_.skin_m);
  ++counters_.list_builds;
  list_ready_ = true;
}

void Engine::pair_forces() {
  GrainState& g = grains_;
  const double dt = settings_.dt_s;
  std::uint64_t contacts = 0;
  for (std::size_t i = 0; i < g.size(); ++i) {
    for (std::uint32_t k = list_.begin(i); k < list_.end(i); ++k) {
      const std::uint32_t j = list_.data()[k];
      const Vec3 d{g.x[i] - g.x[j], g.y[i] - g.y[j], g.z[i] - g.z[j]};
      const double r_sum = g.radius_m[i] + g.radius_m[j];
      const double r2 = dot(d, d);
      if (r2 >= r_sum * r_sum) continue;
      ++contacts;
      const double r = std::sqrt(r2);
      const Vec3 n = (1.0 / r) * d;
      const Vec3 w_sum{g.radius_m[i] * g.wx[i] + g.radius_m[j] * g.wx[j],
                       g.radius_m[i] * g.wy[i] + g.radius_m[j] * g.wy[j],
                       g.radius_m[i] * g.wz[i] + g.radius_m[j] * g.wz[j]};
      const Vec3 v_rel{g.vx[i] - g.vx[j], g.vy[i] - g.vy[j], g.vz[i] - g.vz[j]};
      ContactLawInput<double> in;
      in.overlap_m = r_sum - r;
      in.r_eff_m = g.radius_m[i] * g.radius_m[j] / r_sum;
      in.m_eff_kg = g.mass_kg[i] * g.mass_kg[j] / (g.mass_kg[i] + g.mass_kg[j]);
      in.n = n;
      in.g = v_rel - cross(w_sum, n);
      // the history is stored as seen from the lower id: flip it when i has the higher one
      const double sign = g.id[i] < g.id[j] ? 1.0 : -1.0;
      Vec3& stored = history_.touch(pair_key(g.id[i], g.id[j]), step_);
      Vec3 shear = sign * stored;
      const ContactCoefficients& c = coefficients_.get(g.material[i], g.material[j]);
      const auto out = hertz_mindlin(in, shear, dt, c.kn_pa, c.kt_pa, c.gamma_n, c.gamma_t, c.mu);
      stored = sign * shear;
      const Vec3 t_unit = cross(n, out.tangential);  // torque per unit radius, with a minus
      g.fx[i] += out.force.x; g.fy[i] += out.force.y; g.fz[i] += out.force.z;
      g.fx[j] -= out.force.x; g.fy[j] -= out.force.y; g.fz[j] -= out.force.z;
      g.tx[i] -= g.radius_m[i] * t_unit.x; g.ty[i] -= g.radius_m[i] * t_unit.y; g.tz[i] -= g.radius_m[i] * t_unit.z;
      g.tx[j] -= g.radius_m[j] * t_unit.x; g.ty[j] -= g.radius_m[j] * t_unit.y; g.tz[j] -= g.radius_m[j] * t_unit.z;
    }
  }
  if (step_ % ContactHistory::kSweepEvery == 0) history_.sweep(step_);
  counters_.pair_contacts_last_step = contacts;
}

void Engine::compute_forces() {
  if (!list_ready_) rebuild();
  GrainState& g = grains_;
  g.zero_forces();
  const Vec3 grav = settings_.gravity_m_s2;
  for (std::size_t i = 0; i < g.size(); ++i) {
    g.fx[i] = g.mass_kg[i] * grav.x; g.fy[i] = g.mass_kg[i] * grav.y; g.fz[i] = g.mass_kg[i] * grav.z;
  }
  pair_forces();
  for (auto& b : boundaries_) b->add_forces(g, time_s(), settings_.dt_s, step_);
  forces_ready_ = true;
}

void Engine::step() {
  if (!forces_ready_) compute_forces();
  GrainState& g = grains_;
  const double dt = settings_.dt_s, half = 0.5 * dt;
  const std::size_t n = g.size();
  for (std::size_t i = 0; i < n; ++i) {
    g.vx[i] += half * g.fx[i] * g.inv_mass[i];
    g.vy[i] += half * g.fy[i] * g.inv_mass[i];
    g.vz[i] += half * g.fz[i] * g.inv_mass[i];
    g.wx[i] += half * g.tx[i] * g.inv_inertia[i];
    g.wy[i] += half * g.ty[i] * g.inv_inertia[i];
    g.wz[i] += half * g.tz[i] * g.inv_inertia[i];
    g.x[i] += dt * g.vx[i];
    g.y[i] += dt * g.vy[i];
    g.z[i] += dt * g.vz[i];
  }
  ++step_;
  if (settings_.rebuild_every_step || NeighborList::needs_rebuild(g, settings_.skin_m)) rebuild();
  compute_forces();
  for (std::size_t i = 0; i < n; ++i) {
    g.vx[i] += half * g.fx[i] * g.inv_mass[i];
    g.vy[i] += half * g.fy[i] * g.inv_mass[i];
    g.vz[i] += half * g.fz[i] * g.inv_mass[i];
    g.wx[i] += half * g.tx[i] * g.inv_inertia[i];
    g.wy[i] += half * g.ty[i] * g.inv_inertia[i];
    g.wz[i] += half * g.tz[i] * g.inv_inertia[i];
  }
}

}  // namespace vd
