// The container walls against contact mechanics: the funnel container of docs/physics.md: the scene
// (cylinder, funnel floor, lid) probed with one grain at its edges and at the apex, and a
// grain on a vibrating floor against the free-flight picture and a converged integration.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <tuple>

#include "scenarios/impact_measurement.hpp"
#include "scenarios/small_scenes.hpp"

namespace vd::testing {
using namespace vd::scenarios;
namespace {

constexpr double kR = kDiameter / 2;
constexpr double kCylinderRadius = 0.045, kFunnelDepth = 0.0127, kLidHeight = 0.047;
const double kSlope = kFunnelDepth / kCylinderRadius;        // s: rise of the cone per unit radius
const double kConeCos = 1.0 / std::sqrt(1.0 + kSlope * kSlope);  // c: cos of the cone angle
constexpr double kG = 9.81;

double norm(const Vec3& v) { return std::sqrt(dot(v, v)); }

// Hertz force of a wall contact at rest (docs/physics.md: the contact law, R_eff = R, no velocity)
double wall_hertz(double xi) {
  return xi > 0 ? grain_wall().kn_pa * std::sqrt(kR * xi) * xi : 0.0;
}
// its derivative d F / d xi = (3/2) k_n sqrt(R xi): the contact stiffness
double wall_stiffness(double xi) { return 1.5 * grain_wall().kn_pa * std::sqrt(kR * xi); }

// one grain of the docs/physics.md size and mass in the funnel container, at rest at p
Engine grain_in_funnel(Vec3 p, Vec3 gravity = {0, 0, 0}) {
  GrainState g;
  g.add(p.x, p.y, p.z, kR, grain_mass(), 0);
  EngineSettings s = free_space(kDt);
  s.gravity_m_s2 = gravity;
  Engine e(std::move(g), CoefficientTable(1), s);
  e.add_boundary(std::make_shared<Walls>(
      std::vector<WallShape>{CylinderSideWall{kCylinderRadius},
                             FunnelFloorWall{kFunnelDepth, kCylinderRadius},
                             PlaneWall{{0, 0, kLidHeight}, {0, 0, -1}}},
      Vibration{}, std::vector<ContactCoefficients>{grain_wall()}));
  return e;
}

Vec3 total_force(const Engine& e) {
  const auto& g = e.grains();
  return {g.fx[0], g.fy[0], g.fz[0]};
}

// the wall force on a grain at rest at p, gravity off
Vec3 static_force_at(Vec3 p) {
  Engine e = grain_in_funnel(p);
  e.compute_forces();
  return total_force(e);
}

// unit radial vector at azimuth theta, and the inward normals of the two cone generatrices
// in that meridional plane: the near one (z = s r on the grain's side) and the far one
Vec3 radial(double theta) { return {std::cos(theta), std::sin(theta), 0}; }
Vec3 near_cone_normal(const Vec3& u) { return {-kSlope * kConeCos * u.x, -kSlope * kConeCos * u.y, kConeCos}; }
Vec3 far_cone_normal(const Vec3& u) { return {kSlope * kConeCos * u.x, kSlope * kConeCos * u.y, kConeCos}; }
// height of the grain centre whose distance to the near generatrix at radius r is R - xi
double height_on_cone(double r, double xi) { return kSlope * r + (kR - xi) / kConeCos; }

// An overlap is the difference of two centimetre-sized coordinates: each rounding costs
// ~ulp(5 cm) = 7e-18 m, 4e-13 of the 2e-5 m overlaps used here (3/2 of it in the force); the
// handful of roundings of the placement and the geometry stay 100x below this tolerance.
constexpr double kPlacementTol = 1e-10;

void expect_vector_near(const Vec3& got, const Vec3& want, double rel, const char* what) {
  EXPECT_LE(norm(got - want), rel * norm(want))
      << what << ": got (" << got.x << ", " << got.y << ", " << got.z << ") want (" << want.x
      << ", " << want.y << ", " << want.z << ")";
}

// (a) On the axis the grain touches the cone along a ring, represented by two contacts
// (the two generatrices of any meridional plane) at the same overlap: the sideways parts
// cancel and the total is 2 c F(xi) upwards.
TEST(FunnelContainer, ApexOnTheAxisPushesStraightUp) {
  const double xi = 5e-5;
  const Vec3 f = static_force_at({0, 0, (kR - xi) / kConeCos});
  ASSERT_TRUE(std::isfinite(f.x) && std::isfinite(f.y) && std::isfinite(f.z));
  EXPECT_GT(f.z, 0.0);
  // sideways: the two contacts are mirror images, so only roundoff of F_z survives
  EXPECT_LE(std::hypot(f.x, f.y), 1e-14 * f.z);
  EXPECT_NEAR(f.z / (2 * kConeCos * wall_hertz(xi)), 1.0, kPlacementTol);
  std::printf("apex: F_z %.6e N, |F_xy| / F_z %.1e\n", f.z, std::hypot(f.x, f.y) / f.z);
}

// (b) Just off the axis the near generatrix is closer by s c r and the far one farther: the
// force points up and back towards the axis. At r = 0.1 mm both overlap (s c r < xi_0), at
// r = 0.3 mm only the near one does.
TEST(FunnelContainer, JustOffTheAxisPushesUpAndBackToTheAxis) {
  const double xi0 = 5e-5, z = (kR - xi0) / kConeCos, theta = 0.7;
  const Vec3 u = radial(theta);
  for (double r : {0.1e-3, 0.3e-3}) {
    const Vec3 f = static_force_at(r * u + Vec3{0, 0, z});
    ASSERT_TRUE(std::isfinite(f.x) && std::isfinite(f.y) && std::isfinite(f.z));
    const double xi_near = xi0 + kSlope * kConeCos * r, xi_far = xi0 - kSlope * kConeCos * r;
    const Vec3 want = wall_hertz(xi_near) * near_cone_normal(u) + wall_hertz(xi_far) * far_cone_normal(u);
    EXPECT_LT(dot(f, u), 0.0) << "r=" << r;  // towards the axis
    EXPECT_GT(f.z, 0.0) << "r=" << r;
    EXPECT_LE(std::abs(f.x * u.y - f.y * u.x), 1e-14 * norm(f));  // in the meridional plane
    expect_vector_near(f, want, kPlacementTol, r < 0.2e-3 ? "r=0.1 mm" : "r=0.3 mm");
  }
}

// (c) In the concave cone-cylinder edge the grain touches both surfaces, each at its own
// closest point (the foot on the cone lies at r + (R - xi) s c < 45 mm, inside the rim).
TEST(FunnelContainer, ConeCylinderEdgePushesInwardsAndUp) {
  const double xi_side = 2e-5, xi_cone = 3e-5, theta = 2.0;
  const Vec3 u = radial(theta);
  const double r = kCylinderRadius - kR + xi_side;
  const Vec3 f = static_force_at(r * u + Vec3{0, 0, height_on_cone(r, xi_cone)});
  ASSERT_TRUE(std::isfinite(f.x) && std::isfinite(f.y) && std::isfinite(f.z));
  EXPECT_LT(dot(f, u), 0.0);
  EXPECT_GT(f.z, 0.0);
  const Vec3 want = wall_hertz(xi_side) * Vec3{-u.x, -u.y, 0} + wall_hertz(xi_cone) * near_cone_normal(u);
  expect_vector_near(f, want, kPlacementTol, "cone-cylinder edge");
}

// (d) In the lid-cylinder edge: inwards and down.
TEST(FunnelContainer, LidCylinderEdgePushesInwardsAndDown) {
  const double xi_side = 3e-5, xi_lid = 2e-5, theta = -2.5;
  const Vec3 u = radial(theta);
  const double r = kCylinderRadius - kR + xi_side;
  const Vec3 f = static_force_at(r * u + Vec3{0, 0, kLidHeight - kR + xi_lid});
  ASSERT_TRUE(std::isfinite(f.x) && std::isfinite(f.y) && std::isfinite(f.z));
  EXPECT_LT(dot(f, u), 0.0);
  EXPECT_LT(f.z, 0.0);
  const Vec3 want = wall_hertz(xi_side) * Vec3{-u.x, -u.y, 0} + wall_hertz(xi_lid) * Vec3{0, 0, -1};
  expect_vector_near(f, want, kPlacementTol, "lid-cylinder edge");
}

// (e) On the cone at mid radius: one contact, along the cone's inward normal.
TEST(FunnelContainer, MidConePushesAlongTheConeNormal) {
  const double xi = 2e-5, theta = 4.0, r = kCylinderRadius / 2;
  const Vec3 u = radial(theta);
  const Vec3 f = static_force_at(r * u + Vec3{0, 0, height_on_cone(r, xi)});
  ASSERT_TRUE(std::isfinite(f.x) && std::isfinite(f.y) && std::isfinite(f.z));
  EXPECT_LT(dot(f, u), 0.0);
  EXPECT_GT(f.z, 0.0);
  expect_vector_near(f, wall_hertz(xi) * near_cone_normal(u), kPlacementTol, "mid cone");
}

// Continuity across the axis, grain at rest (no history): along y = 0 every contact's
// overlap changes by s c |dx|, so each of the (at most two) contacts changes its force by at
// most k(xi_max) s c dx, k = (3/2) k_n sqrt(R xi) the Hertz stiffness, xi_max the largest
// overlap of the scan (the near one at |x| = 0.5 mm). A contact lost or doubled at the
// axis would jump by ~2 s c F(xi_0) = 0.5 N, 170 times the bound at dx = 0.1 um.
TEST(FunnelContainer, ForceAcrossTheAxisHasNoJump) {
  const double xi0 = 5e-5, z = (kR - xi0) / kConeCos, dx = 1e-7, half_width = 0.5e-3;
  const int n = static_cast<int>(std::lround(half_width / dx));
  const double xi_max = xi0 + kSlope * kConeCos * half_width;
  const double bound = 2 * wall_stiffness(xi_max) * kSlope * kConeCos * dx;
  Engine e = grain_in_funnel({-half_width, 0, z});
  Vec3 prev{};
  double worst = 0, worst_x = 0;
  for (int k = -n; k <= n; ++k) {
    e.grains().x[0] = k * dx;  // exactly 0 at k = 0
    e.compute_forces();
    const Vec3 f = total_force(e);
    ASSERT_TRUE(std::isfinite(f.x) && std::isfinite(f.z));
    ASSERT_GT(f.z, 0.0);
    if (k != 0) {
      ASSERT_LT(f.x * k, 0.0) << "x=" << k * dx;  // restoring, towards the axis
    }
    if (k > -n && norm(f - prev) > worst) { worst = norm(f - prev); worst_x = k * dx; }
    prev = f;
  }
  EXPECT_LE(worst, bound) << "at x=" << worst_x;
  std::printf("static scan: largest step %.3e N at x=%.2e (bound %.3e N)\n", worst, worst_x, bound);
}

// The same crossing with the grain sliding (prescribed x = x0 + v t, v = 1 mm/s, no spin),
// so that the tangential histories are loaded (the grain-wall contacts slide, mu = 0.5).
// Per step dt the overlaps change by dxi = s c v dt; each contact's force then changes by
//   normal:      k(xi_max) dxi (+ damping: m gamma_n v s c sqrt(R dxi))
//   tangential:  mu times the normal change (the Coulomb disk follows F_n), the rescaling
//                of the stored spring with sqrt(xi) (<= mu F_n dxi / 2 xi = mu k dxi / 3),
//                and the spring's own increment k_t sqrt(R xi_max) |g_t| dt, |g_t| <= v.
// Whatever the history does at the axis, a correct contact stays within this bound.
TEST(FunnelContainer, SlidingAcrossTheAxisKeepsTheForceContinuous) {
  const ContactCoefficients c = grain_wall();
  const double xi0 = 5e-5, z = (kR - xi0) / kConeCos, v = 1e-3, x0 = -0.2e-3, m = grain_mass();
  const double dxi = kSlope * kConeCos * v * kDt;
  const double xi_max = xi0 + kSlope * kConeCos * std::abs(x0);
  const double normal = wall_stiffness(xi_max) * dxi + m * c.gamma_n * v * kSlope * kConeCos * std::sqrt(kR * dxi);
  const double tangential = c.mu * normal + c.mu * wall_stiffness(xi_max) * dxi / 3 +
                            c.kt_pa * std::sqrt(kR * xi_max) * v * kDt + m * c.gamma_t * v * std::sqrt(kR * dxi);
  const double bound = 2 * (normal + tangential);  // two contacts at most
  Engine e = grain_in_funnel({x0, 0, z});
  auto& g = e.grains();
  const int n = static_cast<int>(std::lround(2 * std::abs(x0) / (v * kDt)));
  Vec3 prev{};
  double worst = 0, worst_x = 0;
  for (int k = 0; k <= n; ++k) {
    e.set_step_index(static_cast<std::uint64_t>(k));  // the wall histories advance one dt per call
    g.x[0] = x0 + v * kDt * k;
    g.vx[0] = v;
    e.compute_forces();
    const Vec3 f = total_force(e);
    ASSERT_TRUE(std::isfinite(f.x) && std::isfinite(f.z));
    if (k > 0 && norm(f - prev) > worst) { worst = norm(f - prev); worst_x = g.x[0]; }
    prev = f;
  }
  EXPECT_LE(worst, bound) << "force jumps at x=" << worst_x;
  std::printf("sliding traverse: largest step %.3e N at x=%.2e m (bound %.3e N)\n", worst, worst_x, bound);
}

// A grain dropped (from 0.1 mm) onto the apex comes to rest on the axis. With friction the
// rest height is not unique: the tangential springs may carry part of the weight, at most
// mu F_n per contact along the generatrix (vertical share s c), so 2 c F_n (1 +- mu s) = m g
// brackets the overlap. Sideways the two contacts are mirror images: only roundoff
// (ulp(R) = 4e-19 m per operation) may move the grain off the axis.
Engine settled_at_apex() {
  Engine e = grain_in_funnel({0, 0, kR / kConeCos + 1e-4}, {0, 0, -kG});
  e.run(static_cast<std::uint64_t>(0.2 / kDt));
  return e;
}

TEST(FunnelContainer, GrainSettlesAtTheApexOnTheAxis) {
  Engine e = settled_at_apex();
  const auto& g = e.grains();
  const double mg = grain_mass() * kG, mu = grain_wall().mu;
  const auto overlap_for = [&](double fn) { return std::pow(fn / (grain_wall().kn_pa * std::sqrt(kR)), 2.0 / 3.0); };
  const double xi_lo = overlap_for(mg / (2 * kConeCos * (1 + mu * kSlope)));
  const double xi_hi = overlap_for(mg / (2 * kConeCos * (1 - mu * kSlope)));
  const double xi = kR - g.z[0] * kConeCos;
  EXPECT_TRUE(std::isfinite(g.z[0]));
  EXPECT_GE(xi, xi_lo);
  EXPECT_LE(xi, xi_hi);
  EXPECT_LE(std::hypot(g.x[0], g.y[0]), 1e-15);  // 2000 ulp(R); an asymmetry would push by ~xi
  // the wall damping (restitution 0.4) has removed the bounce: rate gamma_n sqrt(R xi) ~ 1e3/s
  EXPECT_LT(std::abs(g.vz[0]), 1e-9);
  std::printf("apex rest: xi %.4e m in [%.4e, %.4e], |r| %.1e m, vz %.1e m/s\n", xi, xi_lo, xi_hi,
              std::hypot(g.x[0], g.y[0]), g.vz[0]);
}

// Once at rest under a constant load the grain must stay where it is. After 0.1 s the bounce
// has decayed by e^-50; a millionth of the overlap (6e-13 m) is far above what is left and far
// below any physical move (the friction bracket above spans 20 % of xi ~ 1e-7 m).
TEST(FunnelContainer, GrainAtRestOnTheAxisStaysPut) {
  Engine e = grain_in_funnel({0, 0, kR / kConeCos + 1e-4}, {0, 0, -kG});
  e.run(static_cast<std::uint64_t>(0.1 / kDt));
  const double z_ref = e.grains().z[0];
  double worst = 0, worst_t = 0;
  for (int k = 0; k < static_cast<int>(0.1 / kDt); ++k) {
    e.step();
    const double d = std::abs(e.grains().z[0] - z_ref);
    if (d > worst) { worst = d; worst_t = e.time_s(); }
  }
  const double xi = kR - z_ref * kConeCos;
  EXPECT_LE(worst, 1e-6 * xi) << "the resting grain moved at t=" << worst_t << " s (x = "
                              << e.grains().x[0] << " m)";
  std::printf("apex at rest: largest move %.3e m at t=%.4f s (overlap %.3e m)\n", worst, worst_t, xi);
}

// ---------------------------------------------------------------------------------------
// A grain on a floor z_w = A sin(w t), nu = 200 Hz, Gamma = A w^2 / g. The grain starts at
// the static overlap xi_s = (m g / (k_n sqrt R))^(2/3) moving with the floor.

constexpr double kNu = 200;
const double kOmega = 2 * M_PI * kNu;
double static_overlap() { return std::pow(grain_mass() * kG / (grain_wall().kn_pa * std::sqrt(kR)), 2.0 / 3.0); }

Engine grain_on_vibrating_floor(const Vibration& vib) {
  GrainState g;
  g.add(0, 0, kR - static_overlap(), kR, grain_mass(), 0);
  g.vz[0] = vib.velocity_z(0);
  EngineSettings s = free_space(kDt);
  s.gravity_m_s2 = {0, 0, -kG};
  Engine e(std::move(g), CoefficientTable(1), s);
  e.add_boundary(std::make_shared<Walls>(std::vector<WallShape>{PlaneWall{}}, vib,
                                         std::vector<ContactCoefficients>{grain_wall()}));
  return e;
}

double floor_overlap(const Engine& e, const Vibration& vib) {
  return kR - (e.grains().z[0] - vib.offset_z(e.time_s()));
}

// Below 1 g the floor never pulls harder than gravity: the contact stays loaded between
// m g (1 - Gamma) and m g (1 + Gamma). Quasi-statically xi = xi_s (1 - Gamma sin)^(2/3); the
// secant stiffness k_n sqrt(R xi_s) = m g / xi_s gives |xi - xi_s| <= m A w^2 / (m g / xi_s)
// = Gamma xi_s, above the exact static extremes (0.31, 0.37 xi_s at Gamma = 0.5) by a factor
// 1.35 that covers the dynamic amplification 1 / (1 - (w / w_0)^2) <= 1.16, w_0 >= 2.7 w
// being the contact frequency sqrt(k / m) at the least loaded overlap, 0.63 xi_s. Below resonance the amplification is
// >= 1: the overlap swings at least as much as the static load change demands (10 % slack).
TEST(VibratingFloor, BelowOneGTheGrainRidesTheFloor) {
  const double gamma = 0.5, xi_s = static_overlap();
  const Vibration vib{gamma * kG / (kOmega * kOmega), kNu};
  Engine e = grain_on_vibrating_floor(vib);
  const double settle = 5 / kNu;  // transients decay at gamma_n sqrt(R xi) / 2 ~ 660/s: e^-16
  double min_xi = INFINITY, dev_up = 0, dev_down = 0;
  for (int k = 0; k < static_cast<int>(15 / kNu / kDt); ++k) {
    e.step();
    if (e.time_s() < settle) continue;
    const double xi = floor_overlap(e, vib);
    min_xi = std::min(min_xi, xi);
    dev_up = std::max(dev_up, xi - xi_s);
    dev_down = std::max(dev_down, xi_s - xi);
  }
  EXPECT_GT(min_xi, 0.0);
  EXPECT_LE(std::max(dev_up, dev_down), gamma * xi_s);
  EXPECT_GE(dev_up, 0.9 * (std::pow(1 + gamma, 2.0 / 3.0) - 1) * xi_s);
  std::printf("Gamma 0.5: min overlap %.3e m, deviation +%.3f / -%.3f xi_s (bound %.2f, floor %.3f)\n",
              min_xi, dev_up / xi_s, dev_down / xi_s, gamma, 0.9 * (std::pow(1 + gamma, 2.0 / 3.0) - 1));
}

// Converged integration of the same 1D law: m z'' = -m g + sqrt(R xi) (k_n xi - m gamma_n g_n),
// xi = R - (z - A sin w t), g_n = z' - A w cos w t, from the same start; RK4 with dt / 100
// (the lift-off phase changes by < 1e-6 rad from dt / 10 to dt / 1000). Returns the first
// lift-off time and the grain's velocity then.
struct LiftOff { double t_s, vz; };
LiftOff reference_lift_off(const Vibration& vib) {
  const double m = grain_mass(), kn = grain_wall().kn_pa, gn = grain_wall().gamma_n;
  const auto xi_at = [&](double t, double z) { return kR - (z - vib.offset_z(t)); };
  const auto accel = [&](double t, double z, double v) {
    const double xi = xi_at(t, z);
    return xi > 0 ? -kG + std::sqrt(kR * xi) * (kn * xi - m * gn * (v - vib.velocity_z(t))) / m : -kG;
  };
  const double h = kDt / 100;
  double z = kR - static_overlap(), v = vib.velocity_z(0), t = 0;
  for (;;) {
    const double k1z = v, k1v = accel(t, z, v);
    const double k2z = v + 0.5 * h * k1v, k2v = accel(t + 0.5 * h, z + 0.5 * h * k1z, v + 0.5 * h * k1v);
    const double k3z = v + 0.5 * h * k2v, k3v = accel(t + 0.5 * h, z + 0.5 * h * k2z, v + 0.5 * h * k2v);
    const double k4z = v + h * k3v, k4v = accel(t + h, z + h * k3z, v + h * k3v);
    const double z_new = z + h / 6 * (k1z + 2 * k2z + 2 * k3z + k4z);
    const double v_new = v + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    const double xi0 = xi_at(t, z), xi1 = xi_at(t + h, z_new);
    if (xi1 <= 0) {
      const double f = xi0 / (xi0 - xi1);
      return {t + f * h, v + f * (v_new - v)};
    }
    z = z_new;
    v = v_new;
    t += h;
  }
}

// Above 1 g a rigid grain would leave the floor when the floor's downward acceleration
// reaches g: sin(w t*) = 1 / Gamma. The soft contact releases later, by at most the time
// it takes to unload from xi_s with no help from the load: half the Hertz contact time of
// the impact whose peak overlap is xi_s, t_c / 2 = 0.52 ms against the 5 ms period. (Up to
// t* the load falls from m g to 0, so the overlap is below xi_s and unloading; after t* the
// floor pulls away, which only shortens the release.) The grain leaves with the floor's
// velocity at that phase plus at most what the contact returns, v_eq = sqrt(2 U(xi_s) / m),
// and what the floor's excess pull g (Gamma sin - 1) adds to the relative velocity after t*.
// Against the converged integration of the same law the engine may differ by the step: the
// damping force uses the half-step velocity (first order) and the crossing is interpolated,
// so one dt in time and one step's velocity change (1 + Gamma) g dt in velocity.
TEST(VibratingFloor, AboveOneGTheGrainLeavesAtTheFreeFlightPhase) {
  const double gamma = 2.0, xi_s = static_overlap(), m = grain_mass(), kn = grain_wall().kn_pa;
  const Vibration vib{gamma * kG / (kOmega * kOmega), kNu};
  Engine e = grain_on_vibrating_floor(vib);
  double prev_xi = floor_overlap(e, vib), prev_v = e.grains().vz[0];
  LiftOff lift{NAN, NAN};
  for (int k = 0; k < static_cast<int>(1 / kNu / kDt); ++k) {
    e.step();
    const double xi = floor_overlap(e, vib), v = e.grains().vz[0];
    ASSERT_GT(prev_xi, 0.0) << "separated before the first lift-off was seen";
    if (xi <= 0) {
      const double f = prev_xi / (prev_xi - xi);
      lift = {e.time_s() - kDt * (1 - f), prev_v + f * (v - prev_v)};
      break;
    }
    prev_xi = xi;
    prev_v = v;
  }
  ASSERT_TRUE(std::isfinite(lift.t_s)) << "the grain never left the floor in the first period";
  const double phase = kOmega * lift.t_s, phase_rigid = std::asin(1 / gamma);
  const double v_eq = std::sqrt(2 * 0.4 * kn * std::sqrt(kR) * std::pow(xi_s, 2.5) / m);
  const double t_c = hertz_contact_time(v_eq, kR, m, kn);
  EXPECT_GE(phase, phase_rigid);
  EXPECT_LE(phase, phase_rigid + kOmega * t_c / 2);

  const double v_wall = vib.velocity_z(lift.t_s);
  const double pull = kG / kOmega * (gamma * (std::cos(phase_rigid) - std::cos(phase)) - (phase - phase_rigid));
  EXPECT_GT(lift.vz, 0.0);
  EXPECT_LE(std::abs(lift.vz - v_wall), v_eq + pull);

  const LiftOff ref = reference_lift_off(vib);
  EXPECT_NEAR(lift.t_s, ref.t_s, kDt);
  EXPECT_NEAR(lift.vz, ref.vz, (1 + gamma) * kG * kDt);
  std::printf("Gamma 2: lift-off phase %.4f rad (rigid %.4f, allowed lag %.4f; converged %.4f, tol %.4f) | "
              "v %.5f m/s, floor %.5f, |diff| %.2e <= %.2e; converged v %.5f (tol %.1e)\n",
              phase, phase_rigid, kOmega * t_c / 2, kOmega * ref.t_s, kOmega * kDt, lift.vz, v_wall,
              std::abs(lift.vz - v_wall), v_eq + pull, ref.vz, (1 + gamma) * kG * kDt);
}

// A step evaluates only the wall candidates whose gap at the build the grain's displacement
// and the walls' travel since can have closed (Walls::rebuild). Two cases the bound must
// catch with the list of the build, neither triggering a rebuild before the contact: a grain
// at rest 0.2 mm above a floor that vibrates with A = 0.25 mm at 200 Hz (the grain does not
// move; the floor reaches it when A sin(w t) = 0.2 mm, at w t = 0.927, step 54.6), and a
// grain flying at 0.15 m/s at a still floor 0.2 mm below it (it moves 0.2 mm, less than the
// half skin, and touches at step 98.8). Each must touch at the step that gives and follow
// the run that rebuilds its list every step to the bit (one contact, the same terms).
TEST(WallCandidates, EvaluatedOnceTheirGapCanHaveClosed) {
  const double gap = 0.2e-3;
  const auto run = [&](const Vibration& vib, double vz, bool rebuild_every_step) {
    GrainState g;
    g.add(0, 0, kR + gap, kR, grain_mass(), 0);
    g.vz[0] = vz;
    EngineSettings s = free_space(kDt);
    s.rebuild_every_step = rebuild_every_step;
    Engine e(std::move(g), CoefficientTable(1), s);
    auto walls = std::make_shared<Walls>(std::vector<WallShape>{PlaneWall{{0, 0, 0}, {0, 0, 1}}}, vib,
                                         std::vector<ContactCoefficients>{grain_wall()});
    e.add_boundary(walls);
    std::uint64_t first = 0, builds = 0;
    for (std::uint64_t step = 1; step <= 160; ++step) {
      e.step();
      if (first == 0 && walls->contacts_last_step() > 0) {
        first = step;
        builds = e.counters().list_builds;
      }
    }
    return std::tuple{first, builds, e.grains().z[0], e.grains().vz[0]};
  };
  const Vibration shaken{0.25e-3, 200.0}, still{};
  const double w = 2 * M_PI * shaken.frequency_hz;
  const auto expected_step = [](double t_s) { return static_cast<std::uint64_t>(std::ceil(t_s / kDt)); };
  struct Case { Vibration vib; double vz; std::uint64_t step; };
  for (const Case& c : {Case{shaken, 0.0, expected_step(std::asin(gap / shaken.amplitude_m) / w)},
                        Case{still, -0.15, expected_step(gap / 0.15)}}) {
    const auto [first, builds, z, vz] = run(c.vib, c.vz, false);
    const auto [first_ref, builds_ref, z_ref, vz_ref] = run(c.vib, c.vz, true);
    EXPECT_EQ(first, c.step);
    EXPECT_EQ(first_ref, c.step);
    EXPECT_EQ(builds, 1u);  // no rebuild came to the rescue
    EXPECT_EQ(z, z_ref);
    EXPECT_EQ(vz, vz_ref);
    EXPECT_GT(vz, 0.0);  // it was sent back up
  }
}

}  // namespace
}  // namespace vd::testing
