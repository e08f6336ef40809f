#include "geometry/walls.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace vd {

namespace {

int contacts_of(const PlaneWall& w, const Vec3& p, SurfaceContact out[2]) {
  out[0] = {dot(p - w.point, w.normal), w.normal};
  return 1;
}

int contacts_of(const CylinderSideWall& w, const Vec3& p, SurfaceContact out[2]) {
  const double r = std::sqrt(p.x * p.x + p.y * p.y);
  // on the axis every direction is as near; any grain there is far from a real wall
  const Vec3 inward = r > 0 ? Vec3{-p.x / r, -p.y / r, 0} : Vec3{-1, 0, 0};
  out[0] = {w.radius_m - r, inward};
  return 1;
}

int contacts_of(const FunnelFloorWall& w, const Vec3& p, SurfaceContact out[2]) {
  const double s = w.depth_m / w.radius_m;  // slope of the generatrix
  const double c = 1.0 / std::sqrt(1.0 + s * s);
  const double r = std::sqrt(p.x * p.x + p.y * p.y);
  // unit radial direction of the grain's meridional plane (any one on the axis)
  const double ux = r > 0 ? p.x / r : 1.0, uy = r > 0 ? p.y / r : 0.0;
  // near generatrix: line z = s r on the grain's side; the normal points up and inwards
  out[0] = {(p.z - s * r) * c, {-s * c * ux, -s * c * uy, c}};
  // far generatrix, on the opposite side of the axis: its closest point lies on that half
  // line only while r < s z; beyond, the nearest point of it is the apex, which the near
  // generatrix already covers.
  if (r < s * p.z) {
    out[1] = {(p.z + s * r) * c, {s * c * ux, s * c * uy, c}};
    return 2;
  }
  return 1;
}

}  // namespace

int wall_contacts(const WallShape& wall, const Vec3& p, SurfaceContact out[2]) {
  return std::visit([&](const auto& w) { return contacts_of(w, p, out); }, wall);
}

double Vibration::offset_z(double t_s) const {
  return amplitude_m * std::sin(2 * std::numbers::pi * frequency_hz * t_s);
}
double Vibration::acceleration_z(double t_s) const {
  const double omega = 2 * std::numbers::pi * frequency_hz;
  return -amplitude_m * omega * omega * std::sin(omega * t_s);
}
double Vibration::velocity_z(double t_s) const {
  const double omega = 2 * std::numbers::pi * frequency_hz;
  return amplitude_m * omega * std::cos(omega * t_s);
}

Walls::Walls(std::vector<WallShape> shapes, Vibration motion,
             std::vector<ContactCoefficients> wall_coefficients)
    : shapes_(std::move(shapes)), enabled_(shapes_.size(), true), motion_(motion),
      coefficients_(std::move(wall_coefficients)) {}

void Walls::save_histories(const GrainState& g) {
  saved_.clear();
  for (const Part& part : parts_)
    for (const Candidate& c : part.list)
      for (int m = 0; m < 2; ++m)
        if (c.touching[m]) saved_.touch(key(c.wall, m, c.id), 0) = c.shear[m];
  radial_.resize(2 * g.size(), 0.0);
}

void Walls::on_permute(const std::vector<std::uint32_t>& perm) {
  radial_.resize(2 * perm.size(), 0.0);
  const std::vector<double> old = radial_;
  for (std::size_t s = 0; s < perm.size(); ++s) {
    radial_[2 * s] = old[2 * perm[s]];
    radial_[2 * s + 1] = old[2 * perm[s] + 1];
  }
}

void Walls::rebuild(const GrainState& g, double t_s, double skin_m, int part,
                    const SlotRanges& owned) {
  const double z_c = motion_.offset_z(t_s);
  // a grain moves at most half the skin before the next rebuild; the walls move along z by
  // at most 2 A, which changes the distance to the funnel and the lid but not to the side
  const double margin = 0.5 * skin_m + 2 * std::abs(motion_.amplitude_m);
  const double side_margin = 0.5 * skin_m;
  std::vector<Candidate>& list = parts_[part].list;
  list.clear();
  for (const auto& [i0, i1] : owned)
  for (std::size_t i = i0; i < i1; ++i) {
    const Vec3 p{g.x[i], g.y[i], g.z[i] - z_c};
    for (std::size_t w = 0; w < shapes_.size(); ++w) {
      if (!enabled_[w]) continue;
      SurfaceContact sc[2];
      const int k = wall_contacts(shapes_[w], p, sc);
      double nearest = sc[0].distance_m;
      for (int m = 1; m < k; ++m) nearest = std::min(nearest, sc[m].distance_m);
      const bool slides_along = std::holds_alternative<CylinderSideWall>(shapes_[w]);
      if (nearest >= g.radius_m[i] + (slides_along ? side_margin : margin)) continue;
      Candidate c{static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(w), g.id[i], nearest - g.radius_m[i], {0, 0}, {{0, 0, 0}, {0, 0, 0}}};
      for (int m = 0; c.gap_m < 0 && m < 2; ++m) {  // apart at the build: the history has ended
        if (const Vec3* s = saved_.find(key(w, m, g.id[i]))) {
          c.shear[m] = *s;
          c.touching[m] = 1;
        }
      }
      list.push_back(c);
    }
  }
  // Ordered by gap (GapBuckets, up to the margin): a gap closes by at most the grain's
  // displacement and the walls' travel since the build, so add_forces evaluates only the
  // candidates that can have closed theirs; the others never touched since the build.
  Part& P = parts_[part];
  P.z_built_m = z_c;
  P.wall_travel_m = 0;
  P.tested = 0;
  P.gaps.set_range(margin);
  std::vector<std::uint8_t> bucket(list.size());
  for (std::size_t q = 0; q < list.size(); ++q) bucket[q] = static_cast<std::uint8_t>(P.gaps.bucket(list[q].gap_m < 0, list[q].gap_m));
  P.gaps.sort(list, bucket);
}

// The funnel's two apex contacts are labelled near and far from the grain's own radial
// direction u, which flips when its centre crosses the axis. Their histories belong to the
// physical sides of the ring, so when u turns by more than a right angle between two steps
// (a crossing; a grain circling the axis turns u smoothly) the two histories swap.
void Walls::follow_apex_sides(Candidate& c, const Vec3& p, double slope) {
  double* prev = &radial_[2 * c.slot];
  // the far point exists only within r < s z (funnel_contacts): elsewhere there is nothing
  // to swap, and the memory is cleared so that a grain entering the zone is not compared
  // with a direction from long ago
  const double r2 = p.x * p.x + p.y * p.y;
  if (!(r2 < slope * slope * p.z * p.z)) {
    prev[0] = prev[1] = 0;
    return;
  }
  const double r = std::sqrt(r2);
  const double ux = r > 0 ? p.x / r : 1.0, uy = r > 0 ? p.y / r : 0.0;
  if (ux * prev[0] + uy * prev[1] < 0) {
    std::swap(c.shear[0], c.shear[1]);
    std::swap(c.touching[0], c.touching[1]);
  }
  prev[0] = ux;
  prev[1] = uy;
}

BoundaryReport Walls::add_forces(const GrainState& g, ForceView f, double t_s, const ContactStep& step, int part) {
  const double dt_s = step.dt_s;
  const double z_c = motion_.offset_z(t_s);
  const double vz_mid = motion_.velocity_z(t_s - 0.5 * dt_s);
  // The grains' velocities here are those of the last drift, at t - dt/2. Verlet takes the
  // walls' at t, as LAMMPS's wiggling walls do; the resolved scheme's rate must be the
  // overlap's over the last step (its flows run back to that step's overlap), the walls' at
  // t - dt/2 too: with theirs at t, impacts on the floor at Gamma 39.8 came out with up to 13 %
  // too little kinetic energy at 3 dt (bench/results/speed_error_*.md, vibrating floor)
  const double vz_c = step.scheme == Collision::resolved ? vz_mid : motion_.velocity_z(t_s);
  const double az_last = motion_.acceleration_z(t_s - dt_s);  // the walls' at the last evaluation
  std::uint64_t contacts = 0;
  Part& P = parts_[part];
  double work = 0, wall_work = 0, elastic = 0, deepest = 0;
  std::uint32_t deepest_slot = 0;
  // the buckets whose gaps can have closed (rebuild()); the side wall does not move with
  // z, the others by the travel
  P.wall_travel_m = std::max(P.wall_travel_m, std::abs(z_c - P.z_built_m));
  const std::size_t tested = P.gaps.tested(step.grain_moved_m + P.wall_travel_m + step.reach_m);
  P.tested = tested;
  // the contacts to evaluate, then the law over all of them (SIMD lanes), then their forces
  // and ledgers in the same order
  FlatContacts& batch = P.batch;
  batch.clear();
  P.pending.clear();
  for (std::size_t q = 0; q < tested; ++q) {
    Candidate& c = P.list[q];
    const std::size_t i = c.slot;
    const double radius = g.radius_m[i];
    const Vec3 p{g.x[i], g.y[i], g.z[i] - z_c};
    if (const auto* funnel = std::get_if<FunnelFloorWall>(&shapes_[c.wall]))
      follow_apex_sides(c, p, funnel->depth_m / funnel->radius_m);
    SurfaceContact sc[2];
    const int k = wall_contacts(shapes_[c.wall], p, sc);
    for (int m = 0; m < 2; ++m) {
      // out of this step's contacts (the grain's speed against the wall's): the history ends
      const auto speed2 = [&] { return g.vx[i] * g.vx[i] + g.vy[i] * g.vy[i] + (g.vz[i] - vz_c) * (g.vz[i] - vz_c); };
      if (m >= k || !step.takes_part(sc[m].distance_m - radius, speed2)) {
        c.touching[m] = 0;
        c.shear[m] = {0, 0, 0};
        c.a_other[m] = std::numeric_limits<double>::quiet_NaN();
        c.force[m] = {0, 0, 0};
        continue;
      }
      c.touching[m] = 1;  // evaluated; with no overlap (resolved) the history stays zero
      const Vec3& n = sc[m].normal;
      ContactLawInput<double> in;
      in.overlap_m = radius - sc[m].distance_m;
      in.r_eff_m = radius;
      in.m_eff_kg = g.mass_kg[i];
      in.n = n;
      in.g = Vec3{g.vx[i], g.vy[i], g.vz[i] - vz_c} - radius * cross(Vec3{g.wx[i], g.wy[i], g.wz[i]}, n);
      in.xi_ddot_last = -dot(Vec3{g.ax[i], g.ay[i], g.az[i] - az_last}, n);
      in.a_other_last = c.a_other[m];
      batch.push(in, c.shear[m], coefficients_[g.material[i]]);
      P.pending.push_back({static_cast<std::uint32_t>(q), static_cast<std::uint32_t>(m)});
    }
  }
  flat_contact_forces_simd(batch, dt_s, step.scheme);
  for (std::size_t b = 0; b < batch.count; ++b) {
    Candidate& c = P.list[P.pending[b].candidate];
    const int m = static_cast<int>(P.pending[b].point);
    const std::size_t i = c.slot;
    const double radius = g.radius_m[i], xi = batch.overlap[b];
    const Vec3 n{batch.nx[b], batch.ny[b], batch.nz[b]}, force = batch.force(b);
    c.shear[m] = batch.shear(b);
    c.a_other[m] = batch.a_other[b];
    if (xi > 0) ++contacts;
    const Vec3 t_unit = cross(n, batch.tangential(b));
    f.fx[i] += force.x; f.fy[i] += force.y; f.fz[i] += force.z;
    f.tx[i] -= radius * t_unit.x; f.ty[i] -= radius * t_unit.y; f.tz[i] -= radius * t_unit.z;
    if (step.scheme == Collision::resolved) f.add_excess(i, batch.excess[b], n);
    c.force[m] = force;
    c.normal[m] = n;
    // this end's half of the budget (EnergyLedger), the wall's velocity at mid-step
    const Vec3 v_point = Vec3{g.vx[i], g.vy[i], g.vz[i]} - radius * cross(Vec3{g.wx[i], g.wy[i], g.wz[i]}, n);
    work += 0.5 * dt_s * (dot(force, v_point) - force.z * vz_mid);
    wall_work += 0.5 * dt_s * force.z * vz_mid;  // the walls move along z only
    elastic += batch.elastic[b];
    if (!(xi / radius <= deepest)) { deepest = xi / radius; deepest_slot = c.slot; }
  }
  P.contacts = contacts;
  if (part == 0) last_step_ = static_cast<std::uint64_t>(std::llround(t_s / dt_s));
  return {work, wall_work, elastic, deepest, deepest_slot};
}

void Walls::save_state(const GrainState& g, std::vector<double>& out) const {
  save_history(history(), out);
  for (std::size_t id = 0; id < g.size(); ++id) {  // the funnel's side memory, by id
    const std::size_t i = g.slot_of_id[id];
    out.push_back(2 * i + 1 < radial_.size() ? radial_[2 * i] : 0.0);
    out.push_back(2 * i + 1 < radial_.size() ? radial_[2 * i + 1] : 0.0);
  }
}

void Walls::load_state(const GrainState& g, StateReader& in) {
  load_history(saved_, in);
  radial_.assign(2 * g.size(), 0.0);
  for (std::size_t id = 0; id < g.size(); ++id) {
    const std::size_t i = g.slot_of_id[id];
    radial_[2 * i] = in.value("the funnel's side memory");
    radial_[2 * i + 1] = in.value("the funnel's side memory");
  }
}

ContactHistory Walls::history() const {
  ContactHistory out;
  for (const Part& part : parts_)
    for (const Candidate& c : part.list)
      for (int m = 0; m < 2; ++m)
        if (c.touching[m]) out.touch(key(c.wall, m, c.id), last_step_) = c.shear[m];
  return out;
}

BoundaryWork Walls::account_previous(const GrainState& g, double t_mid_s, double dt_s, int part) {
  const double vz_mid = motion_.velocity_z(t_mid_s);
  Part& P = parts_[part];
  double work = 0, wall_work = 0, power = 0;
  for (std::size_t q = 0; q < P.tested; ++q) {  // the others touch nothing
    const Candidate& c = P.list[q];
    const std::size_t i = c.slot;
    const Vec3 w_i{g.wx[i], g.wy[i], g.wz[i]};
    for (int m = 0; m < 2; ++m) {
      if (!c.touching[m]) continue;
      const Vec3 v_point = Vec3{g.vx[i], g.vy[i], g.vz[i]} - g.radius_m[i] * cross(w_i, c.normal[m]);
      const double on_grain = dot(c.force[m], v_point);
      power += on_grain;
      work += 0.5 * dt_s * (on_grain - c.force[m].z * vz_mid);
      wall_work += 0.5 * dt_s * c.force[m].z * vz_mid;
    }
  }
  return {power, work, wall_work};
}

std::uint64_t Walls::contacts_last_step() const { return vd::contacts_last_step(parts_); }

}  // namespace vd
