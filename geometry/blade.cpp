#include "geometry/blade.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace vd {

namespace {

// The closest point of the box to p, with the box turned by the angle whose cosine and sine
// are (c, s): p goes into the box's frame (turned by -theta), is clamped to the half
// extents, and the result comes back to the lab frame.
BladeContact closest_point(const BladeShape& b, double c, double s, const Vec3& p) {
  const double h[3] = {0.5 * b.length_m, 0.5 * b.thickness_m, 0.5 * b.height_m};
  const double z_centre = b.z_bottom_m + h[2];
  const double l[3] = {c * p.x + s * p.y, -s * p.x + c * p.y, p.z - z_centre};
  double q[3], d[3], d2 = 0;
  for (int k = 0; k < 3; ++k) {
    q[k] = std::clamp(l[k], -h[k], h[k]);
    d[k] = l[k] - q[k];
    d2 += d[k] * d[k];
  }
  double distance, n[3];
  if (d2 > 0) {  // outside: a face, an edge or a corner, whichever the clamp lands on
    distance = std::sqrt(d2);
    for (int k = 0; k < 3; ++k) n[k] = d[k] / distance;
  } else {
    // The centre is inside the box: a penetration deeper than the grain's radius, which a
    // time step that resolves the contacts never produces. The nearest face is the least
    // bad answer: it pushes the grain out by the shortest way, and the force stays finite.
    int k_min = 0;
    for (int k = 1; k < 3; ++k)
      if (h[k] - std::abs(l[k]) < h[k_min] - std::abs(l[k_min])) k_min = k;
    const double side = l[k_min] >= 0 ? 1.0 : -1.0;
    distance = -(h[k_min] - std::abs(l[k_min]));
    n[0] = n[1] = n[2] = 0;
    n[k_min] = side;
    q[k_min] = side * h[k_min];
  }
  return {distance,
          {c * n[0] - s * n[1], s * n[0] + c * n[1], n[2]},
          {c * q[0] - s * q[1], s * q[0] + c * q[1], q[2] + z_centre}};
}

}  // namespace

double BladeShape::reach_m() const { return 0.5 * std::hypot(length_m, thickness_m); }

BladeContact blade_contact(const BladeShape& shape, double theta_rad, const Vec3& p) {
  return closest_point(shape, std::cos(theta_rad), std::sin(theta_rad), p);
}

Blade::Blade(BladeShape shape, double moment_of_inertia_kg_m2, std::vector<ContactCoefficients> coefficients)
    : shape_(shape), inertia_(moment_of_inertia_kg_m2), coefficients_(std::move(coefficients)) {
  if (!(inertia_ > 0) || !std::isfinite(inertia_))
    throw std::invalid_argument("Blade: moment of inertia " + std::to_string(inertia_) + " kg m^2: must be > 0");
  if (!(shape_.length_m > 0 && shape_.thickness_m > 0 && shape_.height_m > 0))
    throw std::invalid_argument("Blade: length, thickness and height must be > 0");
}

void Blade::set_state(double theta_rad, double omega_rad_s) {
  theta_ = theta_rad;
  omega_ = omega_rad_s;
}

BoundaryWork Blade::account_previous(const GrainState& g, double, double dt_s, int part) {
  double work = 0, power = 0;
  const Part& P = parts_[part];
  for (std::size_t q = 0; q < P.tested; ++q) {  // the others touch nothing
    const Candidate& c = P.list[q];
    if (!c.touching) continue;
    const std::size_t i = c.slot;
    const Vec3 w_i{g.wx[i], g.wy[i], g.wz[i]};
    const Vec3 v_blade{-omega_ * c.point.y, omega_ * c.point.x, 0};  // omega at the half step
    const Vec3 v_point = Vec3{g.vx[i], g.vy[i], g.vz[i]} - g.radius_m[i] * cross(w_i, c.normal);
    power += dot(c.force, v_point);
    work += 0.5 * dt_s * dot(c.force, v_point - v_blade);
  }
  return {power, work, 0.0};
}

void Blade::save_state(const GrainState&, std::vector<double>& out) const {
  out.insert(out.end(), {theta_, omega_, torque_, kept_torque_});
  save_history(history(), out);
}

void Blade::load_state(const GrainState&, StateReader& in) {
  theta_ = in.value("the blade's angle");
  omega_ = in.value("the blade's angular velocity");
  torque_ = in.value("the blade's torque");
  kept_torque_ = in.value("the blade's kept torque");
  load_history(saved_, in);
}

void Blade::save_histories(const GrainState&) {
  saved_.clear();
  for (const Part& part : parts_)
    for (const Candidate& c : part.list)
      if (c.touching) saved_.touch(history_key(c.id), 0) = c.shear;
}

void Blade::rebuild(const GrainState& g, double, double skin_m, int part, const SlotRanges& owned) {
  const double reach = shape_.reach_m();
  const double z0 = shape_.z_bottom_m, z1 = shape_.z_bottom_m + shape_.height_m;
  const double cos_t = std::cos(theta_), sin_t = std::sin(theta_);
  Part& P = parts_[part];
  std::vector<Candidate>& list = P.list;
  list.clear();
  std::vector<std::uint8_t> bucket;
  P.gaps.set_range(skin_m);  // gaps beyond share the last bucket, tested only past the skin
  for (const auto& [i0, i1] : owned)
    for (std::size_t i = i0; i < i1; ++i) {
      // distance from the centre to the swept cylinder (zero inside it)
      const double dr = std::max(std::hypot(g.x[i], g.y[i]) - reach, 0.0);
      const double dz = std::max({z0 - g.z[i], g.z[i] - z1, 0.0});
      const double margin = g.radius_m[i] + 0.5 * skin_m;
      if (dr * dr + dz * dz >= margin * margin) continue;
      const double gap_m = closest_point(shape_, cos_t, sin_t, {g.x[i], g.y[i], g.z[i]}).distance_m - g.radius_m[i];
      Candidate c{static_cast<std::uint32_t>(i), g.id[i], 0, {0, 0, 0}};
      const Vec3* s = gap_m < 0 ? saved_.find(history_key(g.id[i])) : nullptr;  // apart: the history has ended
      if (s) {
        c.shear = *s;
        c.touching = 1;
      }
      list.push_back(c);
      bucket.push_back(static_cast<std::uint8_t>(P.gaps.bucket(gap_m < 0, gap_m)));
    }
  // Ordered by gap: a gap closes by at most the grain's displacement and the box's since the
  // build, and no point of the box moves further than reach |theta - theta_built| (the
  // chord of its arc), so add_forces evaluates only the candidates that can have closed
  // theirs; most of the swept cylinder's grains are far from the box itself.
  P.gaps.sort(list, bucket);
  P.theta_built_rad = theta_;
  P.turn_rad = 0;
  P.tested = 0;
}

BoundaryReport Blade::add_forces(const GrainState& g, ForceView f, double t_s, const ContactStep& step, int part) {
  const double dt_s = step.dt_s;
  const double cos_t = std::cos(theta_), sin_t = std::sin(theta_);
  const double alpha_kept = kept_torque_ / inertia_;
  Part& P = parts_[part];
  P.turn_rad = std::max(P.turn_rad, std::abs(theta_ - P.theta_built_rad));
  P.tested = P.gaps.tested(step.grain_moved_m + shape_.reach_m() * P.turn_rad + step.reach_m);
  // the contacts to evaluate, then the law over all of them (SIMD lanes: one resolved contact
  // at a time is latency-bound, FlatContacts), then their forces and ledgers in the same order
  FlatContacts& batch = P.batch;
  batch.clear();
  P.pending.clear();
  for (std::size_t q = 0; q < P.tested; ++q) {
    Candidate& c = P.list[q];
    const std::size_t i = c.slot;
    const double radius = g.radius_m[i];
    const BladeContact bc = closest_point(shape_, cos_t, sin_t, {g.x[i], g.y[i], g.z[i]});
    // the blade's surface moves at <= 0.2 m/s: within the reach's margin
    const auto speed2 = [&] { return g.vx[i] * g.vx[i] + g.vy[i] * g.vy[i] + g.vz[i] * g.vz[i]; };
    if (!step.takes_part(bc.distance_m - radius, speed2)) {  // out of this step's contacts: the history ends
      c.touching = 0;
      c.shear = {0, 0, 0};
      c.a_other = std::numeric_limits<double>::quiet_NaN();
      continue;
    }
    c.normal = bc.normal;
    c.point = bc.point;
    c.touching = 1;  // evaluated; with no overlap (resolved) the history stays zero
    const Vec3& n = bc.normal;
    const Vec3 w_i{g.wx[i], g.wy[i], g.wz[i]};
    // the blade's surface at the contact point moves with omega e_z x c
    const Vec3 v_blade{-omega_ * bc.point.y, omega_ * bc.point.x, 0};
    ContactLawInput<double> in;
    in.overlap_m = radius - bc.distance_m;
    in.r_eff_m = radius;
    in.m_eff_kg = g.mass_kg[i];
    in.n = n;
    in.g = Vec3{g.vx[i], g.vy[i], g.vz[i]} - radius * cross(w_i, n) - v_blade;
    // the grain's kept acceleration less the blade's surface's at c: alpha e_z x c, and the
    // centripetal -omega^2 c in the plane
    const Vec3 a_blade{-alpha_kept * bc.point.y - omega_ * omega_ * bc.point.x,
                       alpha_kept * bc.point.x - omega_ * omega_ * bc.point.y, 0};
    in.xi_ddot_last = -dot(Vec3{g.ax[i], g.ay[i], g.az[i]} - a_blade, n);
    in.a_other_last = c.a_other;
    // the blade turns away under the contact: its inertia at c along n is I / lambda^2
    const double lambda = bc.point.x * n.y - bc.point.y * n.x;  // (c x n)_z
    in.m_motion_kg = 1 / (1 / g.mass_kg[i] + lambda * lambda / inertia_);
    batch.push(in, c.shear, coefficients_[g.material[i]]);
    P.pending.push_back(static_cast<std::uint32_t>(q));
  }
  flat_contact_forces_simd(batch, dt_s, step.scheme);
  double torque = 0, kept_torque = 0, work = 0, elastic = 0, deepest = 0;
  std::uint32_t deepest_slot = 0;
  std::uint64_t contacts = 0;
  for (std::size_t b = 0; b < batch.count; ++b) {
    Candidate& c = P.list[P.pending[b]];
    const std::size_t i = c.slot;
    const double radius = g.radius_m[i], xi = batch.overlap[b];
    const Vec3& n = c.normal;
    const Vec3 force = batch.force(b), g_rel{batch.gx[b], batch.gy[b], batch.gz[b]};
    c.shear = batch.shear(b);
    c.a_other = batch.a_other[b];
    if (xi > 0) ++contacts;
    const Vec3 t_unit = cross(n, batch.tangential(b));
    f.fx[i] += force.x; f.fy[i] += force.y; f.fz[i] += force.z;
    f.tx[i] -= radius * t_unit.x; f.ty[i] -= radius * t_unit.y; f.tz[i] -= radius * t_unit.z;
    if (step.scheme == Collision::resolved) f.add_excess(i, batch.excess[b], n);
    // the reaction -F acts on the blade at c: torque (c x -F)_z about the axis
    torque -= c.point.x * force.y - c.point.y * force.x;
    const Vec3 kept = force - batch.excess[b] * n;  // the excess is 0 for Verlet
    kept_torque -= c.point.x * kept.y - c.point.y * kept.x;
    // grain and blade together: the contact's power on their relative motion (the blade's
    // kinetic energy is part of the system's)
    work += 0.5 * dt_s * dot(force, g_rel);  // this end's half (EnergyLedger)
    c.force = force;
    elastic += batch.elastic[b];
    if (!(xi / radius <= deepest)) { deepest = xi / radius; deepest_slot = c.slot; }
  }
  P.torque = torque;
  P.kept_torque = kept_torque;
  P.contacts = contacts;
  if (part == 0) last_step_ = static_cast<std::uint64_t>(std::llround(t_s / dt_s));
  return {work, 0.0, elastic, deepest, deepest_slot};
}

void Blade::kick_drift(double dt_s) {
  omega_ += 0.5 * dt_s * torque_ / inertia_;
  theta_ += dt_s * omega_;
}

void Blade::finish_step(double half_dt_s) {
  // partition 0 then 1, whatever thread computed them: the sum is the same for any thread count
  torque_ = kept_torque_ = 0;
  for (const Part& part : parts_) {
    torque_ += part.torque;
    kept_torque_ += part.kept_torque;
  }
  omega_ += half_dt_s * torque_ / inertia_;
}

ContactHistory Blade::history() const {
  ContactHistory out;
  for (const Part& part : parts_)
    for (const Candidate& c : part.list)
      if (c.touching) out.touch(history_key(c.id), last_step_) = c.shear;
  return out;
}

std::uint64_t Blade::contacts_last_step() const { return vd::contacts_last_step(parts_); }

}  // namespace vd
