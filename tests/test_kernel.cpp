// The vectorised contact kernel against the scalar reference, and the threaded engine
// against itself on one thread.
#include <gtest/gtest.h>

#include <cstring>
#include <random>

#include "geometry/blade.hpp"
#include "geometry/walls.hpp"
#include "kernel/contact_kernel.hpp"
#include "scenarios/small_scenes.hpp"

namespace vd::testing {
using namespace vd::scenarios;
namespace {

// Random touching pairs over two materials and a range of sizes, with random velocities,
// spins and shear histories, from gentle to far beyond the Coulomb cone (so that both the
// sticking and the capped branch run in every SIMD batch).
struct RandomContacts {
  GrainState grains;
  CoefficientArrays coefficients;
  ContactList list;
  ShearArrays shear;
};

// `gap_fraction`: the largest separation, as a fraction of R_i + R_j, of pairs not yet in
// contact (the resolved scheme's pairs within reach); 0: all touch. `one_mix`: every pair of
// materials 1 and 0 (the kernel broadcasts a uniform batch's coefficients), else all four
// mixes in turn (every batch gathers them)
RandomContacts random_contacts(int pairs, std::uint64_t seed, double gap_fraction = 0, bool one_mix = false) {
  RandomContacts r;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  const ContactCoefficients table[2][2] = {{grain_grain(), {100e6, 200e6, 5e4, 2e4, 0.3}},
                                           {{100e6, 200e6, 5e4, 2e4, 0.3}, grain_wall()}};
  r.coefficients.materials = 2;
  for (const auto& row : table)
    for (const auto& c : row) {
      r.coefficients.kn.push_back(c.kn_pa); r.coefficients.kt.push_back(c.kt_pa);
      r.coefficients.gamma_n.push_back(c.gamma_n); r.coefficients.gamma_t.push_back(c.gamma_t);
      r.coefficients.mu.push_back(c.mu);
    }
  r.list.reserve(pairs);
  r.shear.assign(pairs);
  for (int q = 0; q < pairs; ++q) {
    const double ri = 0.002 * (1 + 0.2 * u(rng)), rj = 0.002 * (1 + 0.2 * u(rng));
    Vec3 dir{u(rng), u(rng), u(rng)};
    dir = (1 / std::sqrt(dot(dir, dir))) * dir;
    const double w = 0.5 + 0.5 * u(rng);  // overlaps up to 1 %, gaps up to gap_fraction
    const double dist = (ri + rj) * (1 - 0.01 * w + gap_fraction * (1 - w));
    const Vec3 pi{0.01 * u(rng), 0.01 * u(rng), 0.02 + 0.01 * u(rng)};
    const Vec3 pj = pi - dist * dir;
    const int mi = one_mix ? 1 : q % 2, mj = one_mix ? 0 : (q / 2) % 2;
    const auto i = r.grains.add(pi.x, pi.y, pi.z, ri, grain_mass() * std::pow(ri / 0.002, 3), mi);
    const auto j = r.grains.add(pj.x, pj.y, pj.z, rj, grain_mass() * std::pow(rj / 0.002, 3), mj);
    for (auto s : {i, j}) {
      r.grains.vx[s] = u(rng); r.grains.vy[s] = u(rng); r.grains.vz[s] = u(rng);
      r.grains.wx[s] = 300 * u(rng); r.grains.wy[s] = 300 * u(rng); r.grains.wz[s] = 300 * u(rng);
      // the last step's accelerations (the resolved scheme reads them): up to a strong impact's
      r.grains.ax[s] = 500 * u(rng); r.grains.ay[s] = 500 * u(rng); r.grains.az[s] = 500 * u(rng);
    }
    const double scale = std::pow(10.0, -8 + 4 * (0.5 + 0.5 * u(rng)));  // 1e-8 .. 1e-4 m
    r.shear.x[q] = scale * u(rng); r.shear.y[q] = scale * u(rng); r.shear.z[q] = scale * u(rng);
    r.list.i[q] = i; r.list.j[q] = j; r.list.k[q] = q; r.list.m[q] = mi * 2 + mj;
  }
  r.list.count = pairs;
  return r;
}

// Both kernels evaluate the same template; they may differ only where the compiler fuses a
// multiply and an add in one and not the other (FMA contraction): one rounding of the
// larger operand each time. The law subtracts nearly equal terms (the damping against the
// spring, the normal part of g against g, and xi = R_i + R_j - r itself, a difference of
// lengths 100x larger), so the error scale is that of the terms, not of the result:
// sqrt(R xi) (k_n (R_i + R_j) + m gamma_n |g| + k_t |s| + m gamma_t |g|) for the force,
// |s| + |g| dt for the shear, with |g| bounded by the speeds of both surfaces. Around 60
// dependent operations, each rounding differently where one kernel fused: we allow 1e-13 of
// that scale (~900 ulps; measured worst 1.2e-14 on these 1400 contacts). A wrong lane, a
// missed select or a lost padding copy is off by order one.
// The resolved scheme adds pairs up to a few micrometres apart and the sub-stepped normal
// force, whose overlaps reach |xi| + |g| dt: that is the scale there.
void check_simd_against_scalar(Collision scheme) {
  const bool resolved = scheme == Collision::resolved;
  int capped = 0, apart = 0;
  double worst_force = 0, worst_shear = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    // never a multiple of 8
    RandomContacts a = random_contacts(61 + static_cast<int>(seed), seed, resolved ? 0.004 : 0.0, seed % 4 == 0);
    RandomContacts b = a;
    const ShearArrays before = a.shear;
    a.list.pad(1);
    b.list.pad(simd_width(scheme));
    contact_forces_scalar(a.grains, a.coefficients, kDt, a.list, a.shear, scheme);
    contact_forces_simd(b.grains, b.coefficients, kDt, b.list, b.shear, scheme);
    const GrainState& g = a.grains;
    for (std::size_t q = 0; q < a.list.count; ++q) {
      const auto i = a.list.i[q], j = a.list.j[q], m = a.list.m[q];
      const double dist = std::sqrt(std::pow(g.x[i] - g.x[j], 2) + std::pow(g.y[i] - g.y[j], 2) + std::pow(g.z[i] - g.z[j], 2));
      const double xi = g.radius_m[i] + g.radius_m[j] - dist;
      const double r_eff = g.radius_m[i] * g.radius_m[j] / (g.radius_m[i] + g.radius_m[j]);
      const double m_eff = g.mass_kg[i] * g.mass_kg[j] / (g.mass_kg[i] + g.mass_kg[j]);
      const auto speed = [&](std::size_t s) {
        return std::sqrt(g.vx[s] * g.vx[s] + g.vy[s] * g.vy[s] + g.vz[s] * g.vz[s]) +
               g.radius_m[s] * std::sqrt(g.wx[s] * g.wx[s] + g.wy[s] * g.wy[s] + g.wz[s] * g.wz[s]);
      };
      const double g_max = speed(i) + speed(j);
      const double s_mag = std::sqrt(before.x[q] * before.x[q] + before.y[q] * before.y[q] + before.z[q] * before.z[q]);
      const auto& c = a.coefficients;
      if (xi <= 0) {  // apart: no history, no tangential force
        ++apart;
        EXPECT_EQ(a.shear.x[q], 0.0); EXPECT_EQ(a.shear.y[q], 0.0); EXPECT_EQ(a.shear.z[q], 0.0);
        EXPECT_EQ(a.list.ux[q], 0.0); EXPECT_EQ(a.list.uy[q], 0.0); EXPECT_EQ(a.list.uz[q], 0.0);
      }
      const double xi_scale = resolved ? std::abs(xi) + g_max * kDt : xi;
      const double f_scale = std::sqrt(r_eff * xi_scale) * (c.kn[m] * (g.radius_m[i] + g.radius_m[j]) + m_eff * c.gamma_n[m] * g_max +
                                                      c.kt[m] * (s_mag + g_max * kDt) + m_eff * c.gamma_t[m] * g_max);
      const double s_scale = s_mag + g_max * kDt;
      const double df = std::max({std::abs(a.list.fx[q] - b.list.fx[q]), std::abs(a.list.fy[q] - b.list.fy[q]),
                                  std::abs(a.list.fz[q] - b.list.fz[q]), std::abs(a.list.ux[q] - b.list.ux[q]),
                                  std::abs(a.list.uy[q] - b.list.uy[q]), std::abs(a.list.uz[q] - b.list.uz[q])});
      const double ds = std::max({std::abs(a.shear.x[q] - b.shear.x[q]), std::abs(a.shear.y[q] - b.shear.y[q]),
                                  std::abs(a.shear.z[q] - b.shear.z[q])});
      EXPECT_LE(df, 1e-13 * f_scale) << "seed " << seed << " contact " << q;
      EXPECT_LE(ds, 1e-13 * s_scale) << "seed " << seed << " contact " << q;
      // the stored energy: the force scale times the overlap and shear scales
      EXPECT_LE(std::abs(a.list.elastic[q] - b.list.elastic[q]), 1e-13 * f_scale * (xi_scale + s_scale))
          << "seed " << seed << " contact " << q;
      worst_force = std::max(worst_force, df / f_scale);
      worst_shear = std::max(worst_shear, ds / s_scale);
      // contacts at the Coulomb cap: |F_t| = mu |F_n|, with u = n x F_t so |u| = |F_t|
      const double ut = std::sqrt(a.list.ux[q] * a.list.ux[q] + a.list.uy[q] * a.list.uy[q] + a.list.uz[q] * a.list.uz[q]);
      const double ft = std::sqrt(a.list.fx[q] * a.list.fx[q] + a.list.fy[q] * a.list.fy[q] + a.list.fz[q] * a.list.fz[q]);
      const double fn = std::sqrt(std::max(0.0, ft * ft - ut * ut));
      if (std::abs(ut - c.mu[m] * fn) < 1e-9 * ft) ++capped;
    }
  }
  std::printf("%s, SIMD width %zu: worst difference %.2e of the force scale, %.2e of the shear scale; %d capped "
              "contacts, %d apart\n", resolved ? "resolved" : "verlet", simd_width(scheme), worst_force, worst_shear, capped, apart);
  EXPECT_GT(capped, 100);  // the sliding branch ran, beside the sticking one
  if (resolved) {
    EXPECT_GT(apart, 100);
  }
}

TEST(ContactKernel, SimdMatchesScalarReference) { check_simd_against_scalar(Collision::verlet); }
TEST(ContactKernel, SimdMatchesScalarReferenceResolved) { check_simd_against_scalar(Collision::resolved); }

// The flat bodies' lanes (walls, blade: FlatContacts) against the same law one contact at a
// time, over random contacts of a grain with a flat body, touching or (resolved) up to a few
// micrometres apart, with the blade's recoil in the normal motion's mass for half of them
// (m_motion below m_eff) and the last evaluation's other forces known or not (NaN). The
// error scale is the pairs' one above with R_eff = R and no second grain.
void check_flat_simd_against_scalar(Collision scheme) {
  const bool resolved = scheme == Collision::resolved;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  const ContactCoefficients c = grain_wall();
  FlatContacts batch;
  std::vector<ContactLawInput<double>> inputs;
  std::vector<Vec3> shears;
  for (int q = 0; q < 203; ++q) {  // not a multiple of the width
    const double radius = 0.002 * (1 + 0.2 * u(rng)), mass = grain_mass() * std::pow(radius / 0.002, 3);
    ContactLawInput<double> in;
    in.overlap_m = radius * (resolved ? 0.006 * u(rng) + 0.004 : 0.005 * (1 + u(rng)));
    in.r_eff_m = radius;
    in.m_eff_kg = mass;
    in.m_motion_kg = q % 2 ? 1 / (1 / mass + 0.3 * (1 + u(rng)) / mass) : 0.0;
    Vec3 n{u(rng), u(rng), u(rng)};
    in.n = (1 / std::sqrt(dot(n, n))) * n;
    in.g = {u(rng), u(rng), u(rng)};
    in.xi_ddot_last = 500 * u(rng);
    in.a_other_last = q % 3 ? 500 * u(rng) : std::numeric_limits<double>::quiet_NaN();
    const double scale = std::pow(10.0, -8 + 4 * (0.5 + 0.5 * u(rng)));
    const Vec3 shear{scale * u(rng), scale * u(rng), scale * u(rng)};
    batch.push(in, shear, c);
    inputs.push_back(in);
    shears.push_back(shear);
  }
  flat_contact_forces_simd(batch, kDt, scheme);
  double worst = 0;
  for (std::size_t q = 0; q < inputs.size(); ++q) {
    const ContactLawInput<double>& in = inputs[q];
    Vec3 shear = shears[q];
    const auto out = resolved ? hertz_mindlin<Collision::resolved>(in, shear, kDt, c.kn_pa, c.kt_pa, c.gamma_n, c.gamma_t, c.mu)
                              : hertz_mindlin(in, shear, kDt, c.kn_pa, c.kt_pa, c.gamma_n, c.gamma_t, c.mu);
    const double g_max = std::sqrt(dot(in.g, in.g)), s_mag = std::sqrt(dot(shears[q], shears[q]));
    const double xi_scale = std::abs(in.overlap_m) + g_max * kDt;
    const double f_scale = std::sqrt(in.r_eff_m * xi_scale) * (c.kn_pa * in.r_eff_m + in.m_eff_kg * c.gamma_n * g_max +
                                                               c.kt_pa * (s_mag + g_max * kDt) + in.m_eff_kg * c.gamma_t * g_max);
    const double s_scale = s_mag + g_max * kDt;
    const Vec3 df = batch.force(q) - out.force, dft = batch.tangential(q) - out.tangential, ds = batch.shear(q) - shear;
    const double f_err = std::max(std::sqrt(dot(df, df)), std::sqrt(dot(dft, dft)));
    EXPECT_LE(f_err, 1e-13 * f_scale) << "contact " << q;
    EXPECT_LE(std::sqrt(dot(ds, ds)), 1e-13 * s_scale) << "contact " << q;
    EXPECT_LE(std::abs(batch.excess[q] - out.excess_n), 1e-13 * f_scale) << "contact " << q;
    EXPECT_LE(std::abs(batch.elastic[q] - out.elastic_j), 1e-13 * f_scale * (xi_scale + s_scale)) << "contact " << q;
    if (resolved) {
      // a_other is an acceleration: the force scale over the motion's mass
      const double m = in.m_motion_kg > 0 ? in.m_motion_kg : in.m_eff_kg;
      EXPECT_LE(std::abs(batch.a_other[q] - out.a_other), 1e-13 * (f_scale / m + std::abs(in.xi_ddot_last))) << "contact " << q;
    }
    worst = std::max(worst, f_err / f_scale);
  }
  std::printf("flat contacts, %s: worst force difference %.2e of its scale\n", resolved ? "resolved" : "verlet", worst);
}

TEST(ContactKernel, FlatSimdMatchesScalarReference) { check_flat_simd_against_scalar(Collision::verlet); }
TEST(ContactKernel, FlatSimdMatchesScalarReferenceResolved) { check_flat_simd_against_scalar(Collision::resolved); }

// A vibrated bed in the funnel container: grains fall from a lattice into the floor at
// Gamma = 39.8 and collide for 20000 steps, across neighbour rebuilds, Morton sorts, wall
// and pair histories. One and two threads must give the same bits.
Engine vibrated_bed(int threads, bool simd, double z_lowest_m = 0.015, double dt_s = kDt,
                    Collision scheme = Collision::verlet) {
  GrainState g;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> jitter(-1e-4, 1e-4);
  for (int k = 0; k < 400; ++k) {  // 4 layers of 10 x 10
    const int layer = k / 100, a = k % 100;
    const double x = -0.02 + 0.0045 * (a % 10) + jitter(rng), y = -0.02 + 0.0045 * (a / 10) + jitter(rng);
    g.add(x, y, z_lowest_m + 0.0045 * layer + jitter(rng), kDiameter / 2, grain_mass(), 0);
  }
  EngineSettings s = free_space(dt_s);
  s.gravity_m_s2 = {0, 0, -9.81};
  s.threads = threads;
  s.simd = simd;
  s.collision = scheme;
  CoefficientTable table(1);
  table.set(0, 0, grain_grain());
  Engine e(std::move(g), table, s);
  const double amplitude = 39.8 * 9.81 / std::pow(2 * M_PI * 200, 2);
  e.add_boundary(std::make_shared<Walls>(
      std::vector<WallShape>{CylinderSideWall{0.045}, FunnelFloorWall{0.0127, 0.045}, PlaneWall{{0, 0, 0.047}, {0, 0, -1}}},
      Vibration{amplitude, 200}, std::vector<ContactCoefficients>{grain_wall()}));
  return e;
}

std::vector<double> state_by_id(const Engine& e) {
  const GrainState& g = e.grains();
  std::vector<double> out;
  for (std::size_t id = 0; id < g.size(); ++id) {
    const std::size_t i = g.slot_of_id[id];
    for (const auto* a : {&g.x, &g.y, &g.z, &g.vx, &g.vy, &g.vz, &g.wx, &g.wy, &g.wz, &g.fx, &g.fz, &g.tz})
      out.push_back((*a)[i]);
  }
  return out;
}

// the same bed with the blade turning in it
Engine vibrated_bed_with_blade(int threads, std::shared_ptr<Blade>* blade_out = nullptr, double dt_s = kDt,
                               Collision scheme = Collision::verlet) {
  Engine e = vibrated_bed(threads, true, 0.0235, dt_s, scheme);  // above the blade's top at 21 mm
  BladeShape shape;
  shape.z_bottom_m = 0.006;
  auto blade = std::make_shared<Blade>(shape, 3.53e-7, std::vector<ContactCoefficients>{grain_wall()});
  e.add_boundary(blade);
  if (blade_out) *blade_out = blade;
  return e;
}

// Stopped at T/2 and resumed from the checkpoint, a run ends in the same bits as the run
// that went on: the checkpoint holds every grain's state and forces, every history by id,
// the counters and the boundaries' own state, and both runs continue from the same sorted
// rebuild.
void check_resume(Collision scheme) {
  std::shared_ptr<Blade> blade_a, blade_b;
  Engine a = vibrated_bed_with_blade(2, &blade_a, kDt, scheme);
  a.run(6000);
  const EngineSnapshot state = a.snapshot();
  a.run(6000);

  Engine b = vibrated_bed_with_blade(1, &blade_b, kDt, scheme);  // another engine, another thread count
  b.restore(state);
  EXPECT_EQ(b.step_index(), 6000u);
  b.run(6000);
  const auto sa = state_by_id(a), sb = state_by_id(b);
  ASSERT_EQ(sa.size(), sb.size());
  EXPECT_EQ(std::memcmp(sa.data(), sb.data(), sa.size() * sizeof(double)), 0);
  EXPECT_EQ(blade_a->theta(), blade_b->theta());
  EXPECT_EQ(blade_a->omega(), blade_b->omega());
  EXPECT_NE(blade_a->omega(), 0.0);
  EXPECT_GT(a.counters().pair_contacts_last_step, 3u);
  EXPECT_GT(a.counters().list_builds, 100u);  // many rebuilds and sorts after the checkpoint
  EXPECT_EQ(a.counters().sorts, b.counters().sorts);
  ASSERT_GT(state.contact_keys.size(), 3u);
  ASSERT_EQ(state.boundaries.size(), 2u);

  // a snapshot that does not fit the engine is refused, naming the part, before anything changes
  const auto refused = [&](const EngineSnapshot& bad, const std::string& says) {
    Engine c = vibrated_bed_with_blade(1, nullptr, kDt, scheme);
    const auto before = state_by_id(c);
    try {
      c.restore(bad);
      ADD_FAILURE() << "accepted: " << says;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << e.what();
    }
    const auto after = state_by_id(c);
    EXPECT_EQ(std::memcmp(before.data(), after.data(), before.size() * sizeof(double)), 0) << says;
  };
  Engine small = two_grains(0.1, kDt, grain_grain());
  EXPECT_THROW(small.restore(state), std::invalid_argument);  // another engine's
  EngineSnapshot bad = state;
  bad.grains[18 * 7 + 4] = std::nan("");
  refused(bad, "grain 7: vy_m_s = nan is not finite");
  bad = state;
  bad.grains[18 * 5 + 0] = 2e6;
  refused(bad, "grain 5: x_m = 2000000.000000 is beyond 1e6");
  bad = state;
  bad.grains.resize(bad.grains.size() - 18);
  refused(bad, "grains' rows");
  bad = state;
  bad.contact_keys[2] = pair_key(3, static_cast<std::uint32_t>(a.grains().size()));
  refused(bad, "contact 2 joins grains 3 and");
  bad = state;
  bad.contact_shear_m.pop_back();
  refused(bad, "shear components");
  bad = state;
  std::swap(bad.boundaries[0], bad.boundaries[1]);
  refused(bad, "boundary 0 is '" + state.boundaries[1].name + "'");
  bad = state;
  bad.boundaries.pop_back();
  refused(bad, "holds 1 boundaries");
  bad = state;
  bad.step = std::uint64_t{1} << 60;
  refused(bad, "beyond any run");
  // a boundary's block of the wrong length is refused too (the engine is then discarded)
  bad = state;
  bad.boundaries[1].values.push_back(0.0);
  Engine c = vibrated_bed_with_blade(1, nullptr, kDt, scheme);
  EXPECT_THROW(c.restore(bad), std::invalid_argument);
}

TEST(Checkpoint, ResumedRunIsBitwiseIdentical) { check_resume(Collision::verlet); }
TEST(Checkpoint, ResumedRunIsBitwiseIdenticalResolved) { check_resume(Collision::resolved); }

void check_threads(Collision scheme) {
  Engine one = vibrated_bed(1, true, 0.015, kDt, scheme), two = vibrated_bed(2, true, 0.015, kDt, scheme);
  for (int chunk = 0; chunk < 20; ++chunk) {
    one.run(1000);
    two.run(1000);
  }
  const auto a = state_by_id(one), b = state_by_id(two);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(double)), 0);
  // and the run was not trivial
  EXPECT_GT(one.counters().list_builds, 50u);
  EXPECT_GT(one.counters().sorts, 2u);
  const ContactHistory h1 = one.pair_history(), h2 = two.pair_history();
  EXPECT_EQ(h1.size(), h2.size());
  for (const auto& entry : h1.entries()) {
    const Vec3* other = h2.find(entry.key);
    ASSERT_NE(other, nullptr);
    EXPECT_EQ(std::memcmp(&entry.shear, other, sizeof(Vec3)), 0);
  }
}

TEST(Threads, OneAndTwoThreadsGiveTheSameBits) { check_threads(Collision::verlet); }
TEST(Threads, OneAndTwoThreadsGiveTheSameBitsResolved) { check_threads(Collision::resolved); }

}  // namespace
}  // namespace vd::testing

namespace vd::testing {
using namespace vd::scenarios;
namespace {

double kinetic_plus_potential(const Engine& e) {
  const GrainState& g = e.grains();
  const Vec3 grav = e.settings().gravity_m_s2;
  double sum = e.boundary_kinetic_energy_j() + kinetic_energy_j(g);
  for (std::size_t i = 0; i < g.size(); ++i) sum -= g.mass_kg[i] * (grav.x * g.x[i] + grav.y * g.y[i] + grav.z * g.z[i]);
  return sum;
}

// The energy budget of the vibrated bed with the blade: the walls inject energy, contacts
// dissipate it. d(KE + PE) = contact work + wall work; summed as velocity Verlet moves the
// grains (EnergyLedger), the identity holds up to the boundary term (dt^2/8m)(F_end^2 -
// F_start^2) (and its torque and blade counterparts), second order in dt, and round-off.
// The boundary term is set by whatever collisions the last step catches, so its size jumps
// from one dt to the next (measured at 0.1 s: 3.2e-4, 9.6e-5, 2.0e-5, 4.9e-7, 9.3e-7 of the
// wall work at 4, 2, 1, 1/2, 1/4 dt): the test is that the closure is exactly that term, to
// round-off, and that the term is small.
struct Closure {
  double fraction;       // |closure| / wall work
  double rest_fraction;  // |closure - boundary term| / wall work
};

double boundary_term(const Engine& e, const Blade& blade, double dt_s) {
  const GrainState& g = e.grains();
  double sum = dt_s * dt_s / (8 * blade.moment_of_inertia()) * blade.torque() * blade.torque();
  for (std::size_t i = 0; i < g.size(); ++i)
    sum += dt_s * dt_s / 8 * (g.inv_mass[i] * (g.fx[i] * g.fx[i] + g.fy[i] * g.fy[i] + g.fz[i] * g.fz[i]) +
                              g.inv_inertia[i] * (g.tx[i] * g.tx[i] + g.ty[i] * g.ty[i] + g.tz[i] * g.tz[i]));
  return sum;
}

Closure closure_of(double dt_s, double duration_s, Collision scheme = Collision::verlet) {
  std::shared_ptr<Blade> blade;
  Engine e = vibrated_bed_with_blade(1, &blade, dt_s, scheme);
  e.compute_forces();
  const double b0 = boundary_term(e, *blade, dt_s);
  const double e0 = kinetic_plus_potential(e);
  const EnergyLedger l0 = e.energy();
  e.run(static_cast<std::uint64_t>(std::llround(duration_s / dt_s)));
  const EnergyLedger l = e.energy();
  const double change = kinetic_plus_potential(e) - e0;
  const double flowed = l.wall_work_j - l0.wall_work_j;
  const double closure = change - (l.contact_work_j - l0.contact_work_j) - flowed;
  const double dissipated = -(l.contact_work_j - l0.contact_work_j) - (l.elastic_j - l0.elastic_j);
  const double boundary = boundary_term(e, *blade, dt_s) - b0;
  std::printf("%s dt %.3g s: energy change %.4g J, wall work %.4g J, dissipated %.4g J, closure %.3g J (%.2e of the wall work), "
              "boundary term %.3g J, closure - boundary term %.2g J\n",
              scheme == Collision::resolved ? "resolved" : "verlet", dt_s, change, flowed, dissipated, closure, closure / flowed,
              boundary, closure - boundary);
  EXPECT_GT(flowed, 0.0);       // the walls feed the bed
  EXPECT_GT(dissipated, 0.0);   // the contacts dissipate
  return {std::abs(closure / flowed), std::abs((closure - boundary) / flowed)};
}

// Round-off: ~1e4 steps of ~1e3 grains' terms, each ~1e-9 J, against 1.6e-2 J of wall work:
// measured at most 3e-15 J, i.e. 2e-13 of it; required below 1e-12.
constexpr double kRoundOff = 1e-12;

TEST(EnergyBudget, ClosureIsTheBoundaryTermAndSmall) {
  // 0.1 s of a lattice collapsing into the vibrated funnel: violent, the hardest case.
  // The boundary term: a grain in a 1 N collision at the end carries (dt^2/8m) F^2 ~ 1e-7 J
  // at 2 dt against 1.6e-2 J of wall work, so 1e-3 of it bounds a few such grains
  for (double dt : {2 * kDt, kDt / 2}) {
    const Closure c = closure_of(dt, 0.1);
    EXPECT_LT(c.fraction, 1e-3) << "dt=" << dt;
    EXPECT_LT(c.rest_fraction, kRoundOff) << "dt=" << dt;
  }
}

// The resolved force is not the gradient of the stored elastic energy at the sample, but the
// ledger sums the work of the forces applied, whatever they are: the same identity holds.
TEST(EnergyBudget, ClosureHoldsWithTheResolvedScheme) {
  for (double dt : {2 * kDt, kDt / 2}) {
    const Closure c = closure_of(dt, 0.1, Collision::resolved);
    EXPECT_LT(c.fraction, 1e-3) << "dt=" << dt;
    EXPECT_LT(c.rest_fraction, kRoundOff) << "dt=" << dt;
  }
}

// the stability guard: a grain fired into the floor at 50 m/s with a coarse step overlaps it
// by more than a quarter of its radius; the run stops at that step and names the grain
TEST(StabilityGuard, DeepOverlapAndNonFiniteStateStopTheRun) {
  Engine e = grain_on_plane(50.0, 0.0, 4 * kDt, grain_wall());
  try {
    e.run(1000);
    ADD_FAILURE() << "no error";
  } catch (const StabilityError& err) {
    EXPECT_NE(std::string(err.what()).find("grain 1 overlaps a wall"), std::string::npos) << err.what();
    EXPECT_NE(std::string(err.what()).find("at step"), std::string::npos) << err.what();
  }
  EXPECT_LT(e.step_index(), 1000u);
  Engine f = two_grains(0.1, kDt, grain_grain());
  f.grains().vx[1] = NAN;
  try {
    f.run(10);
    ADD_FAILURE() << "no error";
  } catch (const StabilityError& err) {
    EXPECT_NE(std::string(err.what()).find("grain 2 has a non-finite"), std::string::npos) << err.what();
  }
}

}  // namespace
}  // namespace vd::testing
