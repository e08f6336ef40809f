// The blade probe against contact mechanics: static contacts on its faces, edges and corners
// against the Hertz force and the lever arm; a grain on the turning blade against the
// direction of friction; the angular momentum of a grain-blade impact against the exact
// accounting of the LAMMPS torque convention; the resolved scheme's other forces at the
// blade (a chain on its top face against the same chain on the floor, a grain pressed
// against it as it turns away, the kick at every lever arm); the gap bound (a grain at rest
// met by the turning face, a bed's contacts against testing every grain); and 1 against 2
// threads on a bed poured around the blade.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>

#include "geometry/blade.hpp"
#include "scenarios/phase_impacts.hpp"
#include "scenarios/small_scenes.hpp"
#include "tools/scene.hpp"
#include "tools/world.hpp"
#include "tests/scene_text.hpp"

namespace vd::testing {
using namespace vd::scenarios;
namespace {

constexpr double kR = kDiameter / 2;
constexpr double kInertia = 3.53e-7;  // docs/physics.md: 353 g mm^2
const BladeShape kShape{};            // 35 x 6 x 15 mm, lower edge at 6 mm
const double kHx = kShape.length_m / 2, kHy = kShape.thickness_m / 2, kHz = kShape.height_m / 2;
const double kZCentre = kShape.z_bottom_m + kHz;

double norm(const Vec3& v) { return std::sqrt(dot(v, v)); }
Vec3 unit(const Vec3& v) { return (1 / norm(v)) * v; }
// the blade's frame to the lab's: turn by theta about z, the box centred at height kZCentre
Vec3 turn(double theta, const Vec3& v) {
  return {std::cos(theta) * v.x - std::sin(theta) * v.y, std::sin(theta) * v.x + std::cos(theta) * v.y, v.z};
}
Vec3 to_lab(double theta, const Vec3& local) { return turn(theta, local) + Vec3{0, 0, kZCentre}; }
double torque_z(const Vec3& c, const Vec3& f) { return c.x * f.y - c.y * f.x; }  // (c x F)_z

// Hertz force of a grain-blade contact at rest (docs/physics.md: the contact law, R_eff = R, no velocity)
double blade_hertz(double xi) { return grain_wall().kn_pa * std::sqrt(kR * xi) * xi; }

struct Probe {
  Engine engine;
  std::shared_ptr<Blade> blade;
};

// one grain of the docs/physics.md size and mass at p (lab frame) with velocity v and spin w, and
// the free blade at theta, omega; no gravity, no walls
Probe grain_and_blade(Vec3 p, Vec3 v, Vec3 w, double theta, double omega,
                      double max_overlap_fraction = EngineSettings{}.max_overlap_fraction) {
  GrainState g;
  g.add(p.x, p.y, p.z, kR, grain_mass(), 0);
  g.vx[0] = v.x; g.vy[0] = v.y; g.vz[0] = v.z;
  g.wx[0] = w.x; g.wy[0] = w.y; g.wz[0] = w.z;
  EngineSettings settings = free_space(kDt);
  settings.max_overlap_fraction = max_overlap_fraction;
  Probe probe{Engine(std::move(g), CoefficientTable(1), settings),
              std::make_shared<Blade>(kShape, kInertia, std::vector<ContactCoefficients>{grain_wall()})};
  probe.blade->set_state(theta, omega);
  probe.engine.add_boundary(probe.blade);
  return probe;
}

Vec3 grain_force(const Engine& e) { return {e.grains().fx[0], e.grains().fy[0], e.grains().fz[0]}; }
Vec3 grain_torque(const Engine& e) { return {e.grains().tx[0], e.grains().ty[0], e.grains().tz[0]}; }

// An overlap is the difference of centimetre-sized coordinates after a turn into the blade's
// frame and back: each rounding costs ~ulp(2 cm) = 3.5e-18 m, and the dozen of the
// placement, the turn and the clamp ~4e-17 m, 2e-12 of the 2e-5 m overlaps used here (3/2
// of it in the force); the normal's direction is off by ~ulp / (R - xi) = 1e-15. This
// tolerance is 50x above both, and a wrong closest point (a face instead of an edge, a
// normal off by a degree) misses it by orders of magnitude.
constexpr double kPlacementTol = 1e-10;

void expect_vector_near(const Vec3& got, const Vec3& want, double tol, const std::string& what) {
  EXPECT_LE(norm(got - want), tol) << what << ": got (" << got.x << ", " << got.y << ", " << got.z << ") want ("
                                   << want.x << ", " << want.y << ", " << want.z << ")";
}

// (a) A grain at rest pressed on the blade at rest, at overlap xi: the force is the Hertz
// force along the direction from the closest point of the box to the centre, and the
// blade's reaction torque is -(c x F)_z with c that closest point. At rest the relative
// velocity is exactly zero, so neither damping nor friction contributes and the grain's own
// torque is exactly zero. The blade is turned (theta = 0.6) so that the turn into its frame
// is exercised.
struct StaticCase {
  const char* name;
  Vec3 closest;  // blade frame
  Vec3 normal;   // blade frame, from the box towards the centre
};

TEST(BladeContact, StaticForceAndTorqueOnFacesEdgesAndCorners) {
  const double theta = 0.6, xi = 2e-5;
  const StaticCase cases[] = {
      {"side face -y, lever 10 mm", {0.010, -kHy, 0.002}, {0, -1, 0}},
      {"end face +x", {kHx, 0.001, -0.003}, {1, 0, 0}},
      {"top face (no torque)", {-0.008, 0.002, kHz}, {0, 0, 1}},
      {"vertical edge +x -y", {kHx, -kHy, 0.004}, {std::cos(0.7), -std::sin(0.7), 0}},
      {"top edge +y", {0.006, kHy, kHz}, {0, std::cos(0.45), std::sin(0.45)}},
      {"bottom edge -x", {-kHx, -0.001, -kHz}, {-std::cos(1.0), 0, -std::sin(1.0)}},
      {"corner +x +y -z", {kHx, kHy, -kHz}, unit({1, 2, -2})},
  };
  for (const StaticCase& k : cases) {
    const Vec3 centre = to_lab(theta, k.closest + (kR - xi) * k.normal);
    Probe probe = grain_and_blade(centre, {0, 0, 0}, {0, 0, 0}, theta, 0);
    probe.engine.compute_forces();
    const Vec3 f = grain_force(probe.engine);
    ASSERT_TRUE(std::isfinite(f.x) && std::isfinite(f.y) && std::isfinite(f.z)) << k.name;
    const Vec3 want = blade_hertz(xi) * turn(theta, k.normal);
    const Vec3 c = to_lab(theta, k.closest);
    const double torque_want = -torque_z(c, want);
    expect_vector_near(f, want, kPlacementTol * norm(want), k.name);
    EXPECT_LE(std::abs(probe.blade->torque() - torque_want), kPlacementTol * norm(c) * norm(want)) << k.name;
    EXPECT_EQ(norm(grain_torque(probe.engine)), 0.0) << k.name;
    EXPECT_EQ(probe.blade->contacts_last_step(), 1u) << k.name;
    // the geometry the engine used, seen from outside
    const BladeContact bc = blade_contact(kShape, theta, centre);
    EXPECT_NEAR(kR - bc.distance_m, xi, kPlacementTol * xi) << k.name;
    expect_vector_near(bc.point, c, 1e-15, k.name);  // a few ulp(2 cm)
    std::printf("%-28s |F| %.6e N (rel err %.1e), torque %+.6e N m (err %.1e N m, tol %.1e)\n", k.name, norm(f),
                norm(f - want) / norm(want), probe.blade->torque(), std::abs(probe.blade->torque() - torque_want),
                kPlacementTol * norm(c) * norm(want));
  }
}

// Deep penetration (centre inside the box, which a resolved time step never produces): the
// engine's stability guard refuses it; with the guard lifted, the nearest face pushes the
// grain out, by the overlap R + depth, and the force stays finite.
TEST(BladeContact, CentreInsideTheBoxIsPushedOutThroughTheNearestFace) {
  const double theta = -1.1, depth = 1e-3;  // 1 mm inside the -y face; 5.5 and 7.5 mm from the others
  const Vec3 centre = to_lab(theta, {0.012, -kHy + depth, 0});
  Probe guarded = grain_and_blade(centre, {0, 0, 0}, {0, 0, 0}, theta, 0);
  EXPECT_THROW(guarded.engine.compute_forces(), StabilityError);
  Probe probe = grain_and_blade(centre, {0, 0, 0}, {0, 0, 0}, theta, 0, 10.0);
  probe.engine.compute_forces();
  const Vec3 want = blade_hertz(kR + depth) * turn(theta, {0, -1, 0});
  expect_vector_near(grain_force(probe.engine), want, kPlacementTol * norm(want), "inside");
}

// (b) A grain at rest touching the turning blade. The blade's surface moves with
// omega e_z x c at the contact point, so the grain's velocity relative to it is
// g = -omega e_z x c; after one force evaluation the shear history is s = g_t dt and
//   F = sqrt(R xi) (k_n xi - m gamma_n g_n) n - sqrt(R xi) (k_t dt + m gamma_t) g_t,
// below the Coulomb cap here (checked), so friction opposes the grain's velocity relative
// to the surface: it drags the grain along with the blade. The tolerance is the placement
// one: g is computed from the same centimetre coordinates, with relative rounding 1e-15.
TEST(BladeContact, FrictionOnTheTurningBladeOpposesTheRelativeSurfaceVelocity) {
  const ContactCoefficients cc = grain_wall();
  const double theta = 0.3, omega = -1.5, xi = 2e-5, m = grain_mass();
  const StaticCase cases[] = {
      {"side face -y, moving towards the grain", {0.010, -kHy, 0.002}, {0, -1, 0}},
      {"top face, sliding under the grain", {-0.012, 0.001, kHz}, {0, 0, 1}},
  };
  for (const StaticCase& k : cases) {
    const Vec3 centre = to_lab(theta, k.closest + (kR - xi) * k.normal);
    Probe probe = grain_and_blade(centre, {0, 0, 0}, {0, 0, 0}, theta, omega);
    probe.engine.compute_forces();
    const Vec3 n = turn(theta, k.normal), c = to_lab(theta, k.closest);
    const Vec3 v_surface{-omega * c.y, omega * c.x, 0};
    const Vec3 g = -1.0 * v_surface;
    const double g_n = dot(g, n);
    const Vec3 g_t = g - g_n * n;
    const double p = std::sqrt(kR * xi);
    const double fn = p * (cc.kn_pa * xi - m * cc.gamma_n * g_n);
    const Vec3 ft_want = -p * (cc.kt_pa * kDt + m * cc.gamma_t) * g_t;
    ASSERT_LT(norm(ft_want), cc.mu * fn) << k.name << ": the case must stay below the Coulomb cap";
    const Vec3 want = fn * n + ft_want;
    const Vec3 f = grain_force(probe.engine);
    expect_vector_near(f, want, kPlacementTol * norm(want), k.name);
    const Vec3 ft = f - dot(f, n) * n;
    // antiparallel to g_t; the subtraction of F_n leaves ~ulp(F_n) / |F_t| = 3e-14 of noise
    const double cosine = dot(ft, g_t) / (norm(ft) * norm(g_t));
    EXPECT_NEAR(cosine, -1.0, 1e-12) << k.name;
    EXPECT_GT(dot(ft, v_surface), 0.0) << k.name;
    // the grain's own torque -R n x F_t, and the reaction on the blade
    expect_vector_near(grain_torque(probe.engine), -kR * cross(n, ft_want), kPlacementTol * kR * norm(ft_want), k.name);
    EXPECT_LE(std::abs(probe.blade->torque() + torque_z(c, want)), kPlacementTol * norm(c) * norm(want)) << k.name;
    std::printf("%-40s |F_t| %.4e N (rel err of F %.1e), cos(F_t, g_t) %+.15f\n", k.name, norm(ft),
                norm(f - want) / norm(want), cosine);
  }
}

// (c) A grain hits the free blade obliquely, spinning (no walls, no gravity). The contact
// force F acts on the grain's centre and, through the torque -R n x F_t, at the distance R
// from it (LAMMPS's convention, docs/physics.md: the contact law); the reaction acts on the blade at the
// box's surface point c, which lies R - xi from the centre. The two lever arms differ by the
// overlap, so the total angular momentum about z changes at the rate
//   (x - c) x F - R n x F_t = -xi n x F_t = xi tau_z / R       (tau: the grain's torque).
// Velocity Verlet keeps this exactly step by step: with L at the half-step velocities,
// x^{n+1} x v^{n+1/2} = x^n x v^{n+1/2}, so L changes by dt times the total torque at each
// force evaluation, and the full-step L equals it whenever nothing touches. Hence
//   Delta L = sum_n dt xi^n tau_z^n / R   to roundoff, and
//   |Delta L| <= sum_n dt xi^n |F_t^n| <= xi_max mu sum_n dt |F^n|.
// Roundoff: each drift rounds x by ulp(1 cm) / 2 = 1e-18 m against m |v| = 1.6e-4 kg m/s,
// ~2e-22 per step over 400 steps, and the lever arms x - c carry ~ulp(1 cm) against
// |F| ~ 1 N for dt: 1e-22 per contact step; ~1e-19 in all, 1e-13 L0. The tolerance is
// 1e-12 L0; a missing or misplaced reaction (c x F with the wrong c or sign) would change
// L by the blade's share, which is most of L0 here (0.98 L0).
TEST(BladeImpact, AngularMomentumIsConservedUpToTheOverlapLeverArm) {
  const double gap = 1e-4;
  const Vec3 start = to_lab(0, {0.010, -kHy - kR - gap, 0.002});
  Probe probe = grain_and_blade(start, {0.2, 0.5, 0.05}, {3, -2, 30}, 0, 0);
  Engine& e = probe.engine;
  const Blade& b = *probe.blade;
  const auto momentum = [&] {
    const auto& g = e.grains();
    return g.mass_kg[0] * (g.x[0] * g.vy[0] - g.y[0] * g.vx[0]) + g.wz[0] / g.inv_inertia[0] + b.moment_of_inertia() * b.omega();
  };
  const double L0 = momentum();
  double predicted = 0, bound_ft = 0, impulse = 0, xi_max = 0;
  int contact_steps = 0;
  for (int k = 0; k < static_cast<int>(0.005 / kDt); ++k) {
    e.step();
    const auto& g = e.grains();
    const double xi = kR - blade_contact(kShape, b.theta(), {g.x[0], g.y[0], g.z[0]}).distance_m;
    if (xi <= 0) continue;
    ++contact_steps;
    const Vec3 tau = grain_torque(e);
    predicted += kDt * xi * tau.z / kR;
    bound_ft += kDt * xi * norm(tau) / kR;  // |F_t| = |tau| / R
    impulse += kDt * norm(grain_force(e));
    xi_max = std::max(xi_max, xi);
  }
  ASSERT_GT(contact_steps, 5);
  ASSERT_EQ(b.contacts_last_step(), 0u) << "the grain must have left the blade";
  const double dL = momentum() - L0;
  EXPECT_GT(b.omega(), 0.0);  // pushed along +y at x = +10 mm
  EXPECT_LE(std::abs(dL - predicted), 1e-12 * std::abs(L0));
  EXPECT_LE(std::abs(dL), bound_ft);
  EXPECT_LE(std::abs(dL), xi_max * grain_wall().mu * impulse);
  std::printf("impact: L0 %.6e, blade I omega %.4e (%.3f L0), Delta L %.4e (%.2e L0) | predicted %.4e, |diff| %.1e "
              "(tol %.1e) | bounds: sum xi |F_t| dt %.3e, xi_max mu J %.3e | %d contact steps, xi_max %.3e m\n",
              L0, b.moment_of_inertia() * b.omega(), b.moment_of_inertia() * b.omega() / L0, dL, dL / L0, predicted,
              std::abs(dL - predicted), 1e-12 * std::abs(L0), bound_ft, xi_max * grain_wall().mu * impulse,
              contact_steps, xi_max);
}

// ---------------------------------------------------------------------------------------
// (c') The resolved scheme at the blade: its other forces and its recoil.
//
// Three-body chains against the blade: grain B comes at v onto grain A, which rests
// against the blade (no gravity, A 1 um clear of it), so that B's impact drives A into the
// blade while both contacts last. Under the resolved scheme each contact's force is the
// other's "other force" (scenarios/phase_impacts.hpp, the chain on the floor). Returns the
// kinetic energy out (the grains' and the blade's) over in; B's first touch at `phase` of
// a step. A at p_a (lab frame), the blade's surface normal there n.
double blade_chain_energy_ratio(const Vec3& p_a, const Vec3& n, double v, double dt, Collision scheme, double phase) {
  GrainState g;
  g.add(p_a.x, p_a.y, p_a.z, kR, grain_mass(), 0);
  const Vec3 p_b = p_a + (kDiameter + 1e-4 + phase * v * dt) * n;
  g.add(p_b.x, p_b.y, p_b.z, kR, grain_mass(), 0);
  g.vx[1] = -v * n.x; g.vy[1] = -v * n.y; g.vz[1] = -v * n.z;
  Engine e = free_grains(std::move(g), dt, scheme);
  auto blade = std::make_shared<Blade>(kShape, kInertia, std::vector<ContactCoefficients>{grain_wall()});
  e.add_boundary(blade);
  const double e0 = kinetic_energy_j(e.grains());
  e.run(static_cast<std::uint64_t>(3e-3 / dt));  // every contact is over by then
  return (kinetic_energy_j(e.grains()) + e.boundary_kinetic_energy_j()) / e0;
}

// On the blade's top face, on its axis, every force is along z and the blade feels no
// torque: it is a wall, and the chain's energy out must be the same chain's on a static
// floor of the blade's material, for both schemes and every onset phase, to the round-off
// of the two geometries (an ulp of the 2 cm coordinates, 3.5e-18 m, is 3.5e-12 of the
// ~1 um overlaps; 1e-11 here). The resolved scheme's floor contact takes its other
// forces from the grain's kept acceleration, extrapolated from the contact's last two
// evaluations; the blade's contacts, which held them, were off by up to 4.2e-3.
TEST(BladeChain, OnTheTopFaceIsTheChainOnTheFloor) {
  const Vec3 top{0, 0, kShape.z_bottom_m + kShape.height_m + kR + 1e-6};
  double worst = 0;
  for (Collision scheme : {Collision::verlet, Collision::resolved})
    for (double dt : {kDt, 3 * kDt})
      for (int k = 0; k < kOnsetPhases; ++k) {
        const double phase = (k + 0.5) / kOnsetPhases;
        const double on_blade = blade_chain_energy_ratio(top, {0, 0, 1}, 0.1, dt, scheme, phase);
        const double on_floor = chain_energy_ratio(0.1, dt, scheme, phase);
        worst = std::max(worst, std::abs(on_blade - on_floor));
        EXPECT_NEAR(on_blade, on_floor, 1e-11) << (scheme == Collision::resolved ? "resolved" : "verlet") << " at "
                                               << dt / kDt << " dt, phase " << phase;
      }
  std::printf("chain on the blade's top face against the floor: largest difference of the energy out %.1e\n", worst);
}

// A grain pressed by a force along y (gravity turned, 9.81 m/s^2) against the blade's side
// face 10 mm from the axis, both at rest at the static Hertz overlap: the torque turns the
// blade away under it, the pair accelerates together (alpha ~ -69 rad/s^2 here, the face
// ~0.69 m/s^2 away from the grain), and the grain settles at the smaller overlap of that
// motion (F = m (g - a_face), 0.953 of the static one). The resolved contact's other forces
// must include the blade's acceleration, as a wall's include the floor's: held out, the
// overlap after 20 ms was 4.5e-4 too small at dt and 1.4e-3 at 3 dt. Required: within 5e-5
// of the converged one (Verlet at dt / 16) at dt and 3 dt; Verlet's own error is 1.2e-5 at
// 3 dt.
double overlap_pressed_against_turning_blade(double dt, Collision scheme) {
  const double m = grain_mass(), xi_static = std::pow(m * 9.81 / (grain_wall().kn_pa * std::sqrt(kR)), 2.0 / 3);
  GrainState g;
  g.add(0.010, kHy + kR - xi_static, kZCentre, kR, m, 0);
  EngineSettings settings = free_space(dt);
  settings.collision = scheme;
  settings.gravity_m_s2 = {0, -9.81, 0};
  Engine e(std::move(g), CoefficientTable(1), settings);
  auto blade = std::make_shared<Blade>(kShape, kInertia, std::vector<ContactCoefficients>{grain_wall()});
  e.add_boundary(blade);
  e.run(static_cast<std::uint64_t>(0.02 / dt));
  const GrainState& s = e.grains();
  return kR - blade_contact(kShape, blade->theta(), {s.x[0], s.y[0], s.z[0]}).distance_m;
}

TEST(BladeContact, GrainPressedAgainstTheTurningBladeFollowsItsAcceleration) {
  const double ref = overlap_pressed_against_turning_blade(kDt / 16, Collision::verlet);
  for (double f : {1.0, 3.0}) {
    const double verlet = overlap_pressed_against_turning_blade(f * kDt, Collision::verlet) / ref - 1;
    const double resolved = overlap_pressed_against_turning_blade(f * kDt, Collision::resolved) / ref - 1;
    std::printf("pressed against the turning blade, %g dt: overlap error Verlet %+.2e, resolved %+.2e (overlap %.5e m)\n", f,
                verlet, resolved, ref);
    EXPECT_LT(std::abs(resolved), 5e-5) << f << " dt";
  }
}

// A grain at 0.2 m/s onto the side face, head-on, at lever arm x: the blade's angular
// velocity after the impact, mean over kOnsetPhases onset phases. The blade turns away under
// the contact, so the pair's normal motion has the mass 1 / (1 / m + x^2 / I), 0.82 m at
// x = 16 mm. Flows that took the grain's mass alone (the blade as a wall) gave kicks off by
// -2.9e-3 at 2 dt and -4.8e-3 at 3 dt there, more than Verlet's -2.8e-3 at dt; with the
// recoil, 7e-5 and 2e-4. Required at 5 and 16 mm: within 1e-3 of the converged kick (the
// resolved scheme at dt / 32) at 2 dt and 3 dt.
double blade_kick_rad_s(double x, double dt, Collision scheme) {
  const double v = 0.2;
  double sum = 0;
  for (int k = 0; k < kOnsetPhases; ++k) {
    const double phase = (k + 0.5) / kOnsetPhases;
    GrainState g;
    g.add(x, -kHy - kR - 1e-4 - phase * v * dt, kZCentre, kR, grain_mass(), 0);
    g.vy[0] = v;
    Engine e = free_grains(std::move(g), dt, scheme);
    auto blade = std::make_shared<Blade>(kShape, kInertia, std::vector<ContactCoefficients>{grain_wall()});
    e.add_boundary(blade);
    e.run(static_cast<std::uint64_t>(4e-3 / dt));  // the grain has left the blade by then
    sum += blade->omega() / kOnsetPhases;
  }
  return sum;
}

TEST(BladeImpact, KickAtEveryLeverArmIsTheConvergedOne) {
  for (double x : {0.005, 0.016}) {
    const double ref = blade_kick_rad_s(x, kDt / 32, Collision::resolved);
    const double verlet = blade_kick_rad_s(x, kDt, Collision::verlet) / ref - 1;
    const double resolved2 = blade_kick_rad_s(x, 2 * kDt, Collision::resolved) / ref - 1;
    const double resolved3 = blade_kick_rad_s(x, 3 * kDt, Collision::resolved) / ref - 1;
    std::printf("kick at %g mm (%.4f rad/s): error Verlet dt %+.2e, resolved 2 dt %+.2e, 3 dt %+.2e\n", x * 1e3, ref, verlet,
                resolved2, resolved3);
    EXPECT_LT(std::abs(resolved2), 1e-3) << x;
    EXPECT_LT(std::abs(resolved3), 1e-3) << x;
  }
}

// (d) A grain at rest in free space, 1 mm in front of the turning blade's face: the grains
// never move before the hit, so no rebuild comes and the gap closes by the box's turn alone,
// which the step must count (Blade::add_forces). The face meets the grain when it has
// turned by the gap over the lever arm, and pushes it: the first contact is at that angle,
// within a step's turn, and the grain leaves faster than the face.
TEST(BladeContact, TheTurningFaceMeetsAGrainAtRest) {
  const double r = 0.012, gap = 1e-3, omega = 10;
  Probe p = grain_and_blade(to_lab(0, {r, kHy + kR + gap, 0}), {}, {}, 0, omega);
  p.blade->set_state(0, omega);
  // in the blade's frame the centre (r, a) turns by -theta, and touches the face y = kHy when
  // a cos(theta) - r sin(theta) = kHy + R
  const double a = kHy + kR + gap;
  const double theta_touch = std::acos((kHy + kR) / std::hypot(a, r)) - std::atan2(r, a);
  double theta_first = -1;
  for (int step = 0; step < 2000 && theta_first < 0; ++step) {
    p.engine.run(1);
    if (p.blade->contacts_last_step() > 0) theta_first = p.blade->theta();
  }
  ASSERT_GT(theta_first, 0) << "the face passed through the grain";
  const double turn_per_step = omega * kDt;
  EXPECT_GE(theta_first, theta_touch);
  EXPECT_LT(theta_first, theta_touch + 1.01 * turn_per_step);
  p.engine.run(300);
  const GrainState& g = p.engine.grains();
  EXPECT_GT(std::hypot(g.vx[0], g.vy[0]), omega * r);
}

// ---------------------------------------------------------------------------------------
// (e) 1 and 2 threads on a bed poured around the blade: each partition sums its own
// reaction torque and finish_step() adds them in partition order, so the thread count may
// not change a bit of the state.

const std::string kBladeScene = R"(
[scene]
name = "blade determinism"
seed = 7

[container]
radius_m = 0.045
height_m = 0.047
funnel_depth_m = 0.0127
material = "plexiglas"

[vibration]
frequency_hz = 200.0
gamma = 39.8

[grains]
count = 300
diameter_m = 0.004
density_kg_m3 = 8057.2
material = "steel"

[blade]
z_bottom_m = 0.006

)" + testing::kSteelInPlexiglas + R"(
[time]
dt_s = 1.35e-5
duration_s = 0.05
)";

std::vector<std::string> bytes_of(GrainState g) {
  std::vector<std::string> out;
  g.for_each_array([&](auto& a) { out.emplace_back(reinterpret_cast<const char*>(a.data()), a.size() * sizeof(a[0])); });
  return out;
}

TEST(BladeBed, OneAndTwoThreadsAreBitwiseIdentical) {
  const std::string path = (std::filesystem::temp_directory_path() / ("vd_blade_" + std::to_string(::getpid()) + ".toml")).string();
  std::ofstream(path) << kBladeScene;
  const Scene s = load_scene(path);
  std::filesystem::remove(path);
  ASSERT_TRUE(s.blade);
  const World filled = fill(s, nullptr);
  const GrainState bed = filled.engine->grains();
  // the pour kept the grains out of the blade: they rest against it, those wedged under its
  // lower edges pressed by the bed (1.7e-5 m here), within what explicit grains may have
  // (tools/world.cpp: 5 % of a radius), far below a grain poured into the box (>= 2 mm)
  double deepest = 0;
  for (std::size_t i = 0; i < bed.size(); ++i)
    deepest = std::max(deepest, bed.radius_m[i] - blade_contact(filled.blade->shape(), filled.blade->theta(),
                                                                {bed.x[i], bed.y[i], bed.z[i]}).distance_m);
  EXPECT_LT(deepest, 0.05 * kR);
  std::printf("poured bed: deepest blade overlap %.3e m (limit %.1e m)\n", deepest, 0.05 * kR);

  struct Result {
    std::vector<std::string> grains;
    std::vector<std::uint32_t> slot_of_id;
    double theta, omega, torque;
    std::uint64_t max_contacts = 0;
  };
  const auto run = [&](int threads) {
    World w = make_world(s, bed, 0.0);
    w.blade->set_state(filled.blade->theta(), 0.0);
    w.engine->set_threads(threads);
    Result r{};
    for (int chunk = 0; chunk < 30; ++chunk) {  // 3000 steps, 0.04 s: eight periods
      w.engine->run(100);
      r.max_contacts = std::max(r.max_contacts, w.blade->contacts_last_step());
    }
    r.grains = bytes_of(w.engine->grains());
    r.slot_of_id = w.engine->grains().slot_of_id;
    r.theta = w.blade->theta();
    r.omega = w.blade->omega();
    r.torque = w.blade->torque();
    return r;
  };
  const Result one = run(1), two = run(2);
  ASSERT_GT(one.max_contacts, 0u) << "the bed never touched the blade: the test would prove nothing";
  EXPECT_NE(one.omega, 0.0);
  ASSERT_EQ(one.grains.size(), two.grains.size());
  for (std::size_t a = 0; a < one.grains.size(); ++a) EXPECT_TRUE(one.grains[a] == two.grains[a]) << "array " << a;
  EXPECT_EQ(one.slot_of_id, two.slot_of_id);
  EXPECT_EQ(one.theta, two.theta);
  EXPECT_EQ(one.omega, two.omega);
  EXPECT_EQ(one.torque, two.torque);
  std::printf("bed of %zu around the blade: theta %.6e rad, omega %.6e rad/s, torque %.3e N m, up to %llu blade contacts\n",
              bed.size(), one.theta, one.omega, one.torque, static_cast<unsigned long long>(one.max_contacts));
}

// (f) The step evaluates only the candidates whose gap to the box can have closed since the
// list was built (Blade::rebuild): the grain's displacement plus the box's own, reach times
// the turn. On the poured bed with the blade set spinning fast (its tip at 0.36 m/s, so that
// it turns through several bucket widths between builds, and heavy, so that the bed does
// not stop it), the contacts of every step are those of testing every grain against the box,
// across rebuilds, re-sorts and histories. (Here the vibrated grains move faster than the
// box's tip, so their displacement covers its turn; (d) tests the turn alone.)
TEST(BladeBed, StepContactsAreThoseOfTestingEveryGrain) {
  const std::string path = (std::filesystem::temp_directory_path() / ("vd_blade_all_" + std::to_string(::getpid()) + ".toml")).string();
  std::string text = kBladeScene;
  text.replace(text.find("[blade]\n"), 8, "[blade]\nmoment_of_inertia_kg_m2 = 1.0\n");
  std::ofstream(path) << text;
  const Scene s = load_scene(path);
  std::filesystem::remove(path);
  const World filled = fill(s, nullptr);
  World w = make_world(s, filled.engine->grains(), 0.0);
  w.blade->set_state(filled.blade->theta(), 20.0);
  const double theta0 = w.blade->theta();
  std::uint64_t touching_steps = 0, contacts = 0;
  for (int step = 0; step < 1500; ++step) {
    w.engine->run(1);
    const GrainState& g = w.engine->grains();
    std::uint64_t all = 0;
    for (std::size_t i = 0; i < g.size(); ++i)
      all += g.radius_m[i] > blade_contact(w.blade->shape(), w.blade->theta(), {g.x[i], g.y[i], g.z[i]}).distance_m;
    ASSERT_EQ(w.blade->contacts_last_step(), all) << "step " << step;
    touching_steps += all > 0;
    contacts += all;
  }
  std::printf("blade turned %.3f rad in 1500 steps, %llu builds; %llu contacts over %llu steps with any\n",
              w.blade->theta() - theta0, static_cast<unsigned long long>(w.engine->counters().list_builds),
              static_cast<unsigned long long>(contacts), static_cast<unsigned long long>(touching_steps));
  EXPECT_GT(touching_steps, 1000u) << "the blade touched too little for the test to prove anything";
  EXPECT_GT(std::abs(w.blade->theta() - theta0), 0.1);
}

}  // namespace
}  // namespace vd::testing
