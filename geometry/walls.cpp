#include "geometry/walls.hpp"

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
double Vibration::velocity_z(double t_s) const {
  const double omega = 2 * std::numbers::pi * frequency_hz;
  return amplitude_m * omega * std::cos(omega * t_s);
}

Walls::Walls(std::vector<WallShape> shapes, Vibration motion,
             std::vector<ContactCoefficients> wall_coefficients)
    : shapes_(std::move(shapes)), enabled_(shapes_.size(), true), motion_(motion),
      coefficients_(std::move(wall_coefficients)) {}

namespace {

// the cheap half of each wall's test: false when the grain certainly does not touch it
inline bool may_touch(const PlaneWall&, const Vec3&, double) { return true; }
inline bool may_touch(const CylinderSideWall& w, const Vec3& p, double radius) {
  const double reach = w.radius_m - radius;
  return p.x * p.x + p.y * p.y > reach * reach;
}
inline bool may_touch(const FunnelFloorWall& w, const Vec3& p, double radius) {
  // the near generatrix is the closer one: no contact while z - radius / c >= s r
  const double s = w.depth_m / w.radius_m;
  const double lift = p.z - radius * std::sqrt(1 + s * s);
  return lift < 0 || lift * lift < s * s * (p.x * p.x + p.y * p.y);
}

}  // namespace

// The funnel's two apex contacts are labelled near and far from the grain's own radial
// direction u, which flips when its centre crosses the axis. Their histories belong to the
// physical sides of the ring, so when u turns by more than a right angle between two steps
// (a crossing; a grain circling the axis turns u smoothly) the two histories swap.
void Walls::follow_apex_sides(GrainId id, std::size_t slot, std::size_t wall, const Vec3& p) {
  if (radial_.size() < 2 * (slot + 1)) radial_.resize(2 * (slot + 1), 0.0);
  const double r = std::sqrt(p.x * p.x + p.y * p.y);
  const double ux = r > 0 ? p.x / r : 1.0, uy = r > 0 ? p.y / r : 0.0;
  if (ux * radial_[2 * slot] + uy * radial_[2 * slot + 1] < 0) {
    const auto near = static_cast<std::uint64_t>(2 * wall), far = near + 1;
    history_.swap_entries((near << 32) | id, (far << 32) | id);
  }
  radial_[2 * slot] = ux;
  radial_[2 * slot + 1] = uy;
}

void Walls::on_permute(const std::vector<std::uint32_t>& perm) {
  if (radial_.empty()) return;
  radial_.resize(2 * perm.size(), 0.0);
  const std::vector<double> old = radial_;
  for (std::size_t s = 0; s < perm.size(); ++s) {
    radial_[2 * s] = old[2 * perm[s]];
    radial_[2 * s + 1] = old[2 * perm[s] + 1];
  }
}

void Walls::add_forces(GrainState& g, double t_s, double dt_s, std::uint64_t step) {
  const double z_c = motion_.offset_z(t_s), vz_c = motion_.velocity_z(t_s);
  std::uint64_t contacts = 0;
  for (std::size_t w = 0; w < shapes_.size(); ++w) {
    if (!enabled_[w]) continue;
    // one dispatch per wall and step, then a loop specialised for its shape
    std::visit([&](const auto& shape) {
      for (std::size_t i = 0; i < g.size(); ++i) {
        const double radius = g.radius_m[i];
        const Vec3 p{g.x[i], g.y[i], g.z[i] - z_c};
        if (!may_touch(shape, p, radius)) continue;
        if constexpr (std::is_same_v<std::decay_t<decltype(shape)>, FunnelFloorWall>)
          follow_apex_sides(g.id[i], i, w, p);
        SurfaceContact sc[2];
        const int k = contacts_of(shape, p, sc);
        for (int m = 0; m < k; ++m) {
          if (sc[m].distance_m >= radius) continue;
          ++contacts;
          const Vec3& n = sc[m].normal;
          const Vec3 w_i{g.wx[i], g.wy[i], g.wz[i]};
          ContactLawInput<double> in;
          in.overlap_m = radius - sc[m].distance_m;
          in.r_eff_m = radius;
          in.m_eff_kg = g.mass_kg[i];
          in.n = n;
          in.g = Vec3{g.vx[i], g.vy[i], g.vz[i] - vz_c} - radius * cross(w_i, n);
          // one history per (grain, wall, contact point of that wall)
          const auto contact_id = static_cast<std::uint32_t>(2 * w + m);
          Vec3& shear = history_.touch((std::uint64_t{contact_id} << 32) | g.id[i], step);
          const ContactCoefficients& c = coefficients_[g.material[i]];
          const auto out = hertz_mindlin(in, shear, dt_s, c.kn_pa, c.kt_pa, c.gamma_n, c.gamma_t, c.mu);
          const Vec3 t_unit = cross(n, out.tangential);
          g.fx[i] += out.force.x; g.fy[i] += out.force.y; g.fz[i] += out.force.z;
          g.tx[i] -= radius * t_unit.x; g.ty[i] -= radius * t_unit.y; g.tz[i] -= radius * t_unit.z;
        }
      }
    }, shapes_[w]);
  }
  if (step % ContactHistory::kSweepEvery == 0) history_.sweep(step);
  contacts_ = contacts;
}

}  // namespace vd
