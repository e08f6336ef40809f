#include "tools/world.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "kernel/neighbor_list.hpp"
#include "observables/bed_summary.hpp"
#include "observables/h5.hpp"

namespace vd {

namespace {

// explicit grains may touch (a saved bed at rest does) but not overlap by more than this
// fraction of the smaller radius: anything deeper is an input error, not a contact
constexpr double kMaxInitialOverlap = 0.01;
// Against the blade, five times more: grains wedged between its lower edges and the funnel
// floor carry the bed's sideways push, amplified by the wedge. A poured N = 2600 bed of the
// paper's scene has them at 1.97e-5 m = 0.99 % of a radius (measured), at the grain-grain
// limit; 5 % (1e-4 m for 4 mm grains) is a static force of 2.7 N, 40 % of that whole bed's
// weight, and still twenty times below a grain misplaced into the box (>= 2 mm).
constexpr double kMaxInitialBladeOverlap = 0.05;

double grain_mass(double diameter_m, double density) { return density * M_PI / 6 * std::pow(diameter_m, 3); }

// per grain material: the coefficients against a body made of `body_material`
std::vector<ContactCoefficients> coefficients_against(const Scene& s, const std::string& body_material) {
  std::vector<ContactCoefficients> out(s.materials.size());
  const int cm = s.material_id(body_material);
  for (std::size_t m = 0; m < s.materials.size(); ++m) {
    const auto key = std::make_pair(std::min<int>(m, cm), std::max<int>(m, cm));
    if (s.contacts.count(key)) out[m] = s.contacts.at(key);
  }
  return out;
}

std::vector<ContactCoefficients> wall_coefficients(const Scene& s) {
  if (!s.container) return std::vector<ContactCoefficients>(s.materials.size());
  return coefficients_against(s, s.container->material);
}

CoefficientTable pair_coefficients(const Scene& s) {
  CoefficientTable t(static_cast<int>(s.materials.size()));
  for (const auto& [k, c] : s.contacts) t.set(k.first, k.second, c);
  return t;
}

const char* wall_name(std::size_t w) {
  static const char* names[] = {"side wall", "funnel floor", "lid"};
  return w < 3 ? names[w] : "wall";
}

}  // namespace

BladeShape blade_shape(const BladeDef& b) {
  BladeShape shape;
  shape.length_m = b.length_m;
  shape.thickness_m = b.thickness_m;
  shape.height_m = b.height_m;
  shape.z_bottom_m = b.z_bottom_m;
  return shape;
}

std::vector<WallShape> container_walls(const ContainerDef& c) {
  return {CylinderSideWall{c.radius_m}, FunnelFloorWall{c.funnel_depth_m, c.radius_m},
          PlaneWall{{0, 0, c.height_m}, {0, 0, -1}}};
}

GrainState explicit_grains(const Scene& s, const InitialGrains& initial) {
  GrainState g;
  const int gm = s.material_id(s.grains.material);
  for (const ExplicitGrain& e : initial.grains) {
    const double d = e.diameter_m > 0 ? e.diameter_m : s.grains.diameter_m;
    const double m = e.mass_kg > 0 ? e.mass_kg : grain_mass(d, s.grains.density_kg_m3);
    const auto slot = g.add(e.position.x, e.position.y, e.position.z, d / 2, m, e.material >= 0 ? e.material : gm);
    g.vx[slot] = e.velocity.x; g.vy[slot] = e.velocity.y; g.vz[slot] = e.velocity.z;
    g.wx[slot] = e.spin.x; g.wy[slot] = e.spin.y; g.wz[slot] = e.spin.z;
  }
  const std::string source = fmt::format("{}: [grains] {}", s.file,
      s.grains.initial_csv.empty() ? "initial_state = \"" + s.grains.initial_state + "\"" : "initial_csv = \"" + s.grains.initial_csv + "\"");
  // A state vibrodem wrote (fill, or the end of a run) may hold colliding pairs: in the
  // vibrated N = 2600 bed, 2.0e-5 m = 1.01 % of a radius at t = 0.5 s, and a 1 m/s wall
  // impact reaches 5.5 %. Such a file is held only to the engine's own stability guard.
  const bool engine_state = !s.grains.initial_state.empty();
  const double max_overlap = engine_state ? EngineSettings{}.max_overlap_fraction : kMaxInitialOverlap;
  const double max_blade_overlap = std::max(max_overlap, kMaxInitialBladeOverlap);
  // overlaps, through the neighbour list with no skin
  NeighborList list;
  GrainState copy = g;
  list.build(copy, 1e-12);
  for (std::size_t i = 0; i < copy.size(); ++i) {
    for (auto k = list.begin(i); k < list.end(i); ++k) {
      const auto j = list.data()[k];
      const double dist = std::sqrt(std::pow(copy.x[i] - copy.x[j], 2) + std::pow(copy.y[i] - copy.y[j], 2) + std::pow(copy.z[i] - copy.z[j], 2));
      const double overlap = copy.radius_m[i] + copy.radius_m[j] - dist;
      if (overlap > max_overlap * std::min(copy.radius_m[i], copy.radius_m[j]))
        throw SceneError(fmt::format("{}: grains {} and {} overlap by {:.4g} m (allowed: {} of the smaller radius)",
                                     source, std::min(copy.id[i], copy.id[j]) + 1, std::max(copy.id[i], copy.id[j]) + 1,
                                     overlap, max_overlap));
    }
  }
  if (s.container) {
    const double z_c = Vibration{s.vibration_amplitude_m, s.vibration_frequency_hz}.offset_z(initial.time_s);
    const auto walls = container_walls(*s.container);
    for (std::size_t i = 0; i < g.size(); ++i) {
      const Vec3 p{g.x[i], g.y[i], g.z[i] - z_c};
      for (std::size_t w = 0; w < walls.size(); ++w) {
        SurfaceContact sc[2];
        const int n = wall_contacts(walls[w], p, sc);
        for (int m = 0; m < n; ++m)
          if (sc[m].distance_m < g.radius_m[i] * (1 - max_overlap))
            throw SceneError(fmt::format("{}: grain {} at ({:.4g}, {:.4g}, {:.4g}) m lies outside the container: its centre is "
                                         "{:.4g} m from the {} (radius {:.4g} m; the container frame has the funnel's apex at z = 0)",
                                         source, i + 1, g.x[i], g.y[i], g.z[i], sc[m].distance_m, wall_name(w), g.radius_m[i]));
      }
    }
  }
  if (s.blade) {
    // the blade does not vibrate: its position is the lab frame's at any clock
    const BladeShape shape = blade_shape(*s.blade);
    const double theta_rad = initial.blade ? initial.blade->theta_rad : s.blade->initial_theta_rad;
    for (std::size_t i = 0; i < g.size(); ++i) {
      const BladeContact bc = blade_contact(shape, theta_rad, {g.x[i], g.y[i], g.z[i]});
      if (bc.distance_m < g.radius_m[i] * (1 - max_blade_overlap))
        throw SceneError(fmt::format("{}: grain {} at ({:.4g}, {:.4g}, {:.4g}) m overlaps the blade: its centre is {:.4g} m from "
                                     "the blade's surface (radius {:.4g} m, allowed overlap {} of it; negative: inside; the "
                                     "blade at theta = {} rad)",
                                     source, i + 1, g.x[i], g.y[i], g.z[i], bc.distance_m, g.radius_m[i],
                                     max_blade_overlap, theta_rad));
    }
  }
  return g;
}

World make_world(const Scene& s, GrainState grains, double t_s, WorldMode mode) {
  EngineSettings settings;
  settings.dt_s = s.dt_s;
  settings.collision = s.collision;
  settings.gravity_m_s2 = s.gravity_m_s2;
  settings.skin_m = s.skin_m;
  settings.sort_every_builds = s.sort_every_builds;
  World w;
  w.engine = std::make_unique<Engine>(std::move(grains), pair_coefficients(s), settings);
  w.engine->set_step_index(static_cast<std::uint64_t>(std::llround(t_s / s.dt_s)));
  if (s.container) {
    // the pour: no vibration, lid open
    const bool pour = mode == WorldMode::kPour;
    w.walls = std::make_shared<Walls>(container_walls(*s.container),
                                      pour ? Vibration{} : Vibration{s.vibration_amplitude_m, s.vibration_frequency_hz},
                                      wall_coefficients(s));
    if (pour) w.walls->set_enabled(kLidWall, false);
    w.engine->add_boundary(w.walls);
  }
  if (s.blade) {
    // in the pour too: the grains fall around the free blade, as in the paper's filling
    const BladeDef& b = *s.blade;
    w.blade = std::make_shared<Blade>(blade_shape(b), b.moment_of_inertia_kg_m2, coefficients_against(s, b.material));
    w.blade->set_state(b.initial_theta_rad, mode == WorldMode::kPour ? 0.0 : b.initial_omega_rad_s);
    w.engine->add_boundary(w.blade);
  }
  return w;
}

World fill(const Scene& s, const ProgressFn& progress, const StopFn& stop) {
  if (!s.container) throw SceneError(fmt::format("{}: [grains]: filling needs a [container]; an open scene needs initial_csv", s.file));
  const ContainerDef& c = *s.container;
  const auto sizes = diameter_distribution(s.grains);
  const double d_max = sizes.back().first, r_max = d_max / 2;
  const double a = 1.1 * d_max;       // lattice spacing
  const double jitter = 0.45 * (a - d_max);  // per axis: two sites never come closer than d_max
  const double margin = 0.05 * a;      // from the walls, more than the jitter
  const double slope = c.funnel_depth_m / c.radius_m;
  std::vector<Vec3> sites;
  const int half = static_cast<int>(c.radius_m / a) + 1;
  for (int layer = 0; sites.size() < static_cast<std::size_t>(s.grains.count); ++layer) {
    const double z = r_max + margin + layer * a;
    for (int ix = -half; ix <= half; ++ix)
      for (int iy = -half; iy <= half; ++iy) {
        const double x = ix * a + (layer % 2) * 0.5 * a, y = iy * a;
        const double r = std::hypot(x, y);
        if (r > c.radius_m - r_max - margin) continue;
        if (z < slope * r + r_max * std::sqrt(1 + slope * slope) + margin) continue;
        // around the blade: a jittered grain (up to sqrt(3) jitter from its site) stays clear
        if (s.blade && blade_contact(blade_shape(*s.blade), s.blade->initial_theta_rad, {x, y, z}).distance_m <
                           r_max + std::sqrt(3.0) * jitter + margin)
          continue;
        sites.push_back({x, y, z});
      }
    if (layer > 100000) throw SceneError(fmt::format("{}: [container]: no room to pour grains", s.file));
  }
  std::mt19937_64 rng(s.seed);
  std::uniform_real_distribution<double> u(-jitter, jitter);
  std::vector<double> weights;
  for (const auto& [d, w] : sizes) weights.push_back(w);
  std::discrete_distribution<int> pick(weights.begin(), weights.end());
  GrainState g;
  const int gm = s.material_id(s.grains.material);
  for (int i = 0; i < s.grains.count; ++i) {
    const double d = sizes[pick(rng)].first;
    const Vec3& p = sites[i];
    g.add(p.x + u(rng), p.y + u(rng), p.z + u(rng), d / 2, grain_mass(d, s.grains.density_kg_m3), gm);
  }

  World w = make_world(s, std::move(g), 0.0, WorldMode::kPour);
  Engine& e = *w.engine;
  const std::uint64_t check_every = std::max<std::uint64_t>(1, std::llround(0.005 / s.dt_s));
  const std::uint64_t max_steps = std::llround(s.fill.settle_max_s / s.dt_s);
  const double lid_z = c.height_m;
  double ke_per_grain = INFINITY, top = INFINITY;
  constexpr int kCalmChecks = 4;
  int calm_checks = 0;
  for (std::uint64_t done = 0; done < max_steps;) {
    if (stop && stop()) throw FillStopped(fmt::format("{}: stopped during the fill at t = {:.3f} s", s.file, e.time_s()));
    e.run(check_every);
    done += check_every;
    const BedSummary b = summarize(e.grains(), s.gravity_m_s2);
    ke_per_grain = (b.kinetic_translational_j + b.kinetic_rotational_j) / e.grains().size();
    top = b.max_height_m;
    if (progress && done % (20 * check_every) == 0)
      progress(fmt::format("fill: t = {:.3f} s, kinetic energy per grain {:.3g} J (settling: target below {:.3g} J)",
                           e.time_s(), ke_per_grain, s.fill.settle_ke_per_grain_j));
    // a falling bed passes through low kinetic energy as it rebounds: settled means below
    // the threshold for several checks in a row
    calm_checks = ke_per_grain < s.fill.settle_ke_per_grain_j ? calm_checks + 1 : 0;
    if (calm_checks == kCalmChecks) break;
  }
  if (calm_checks < kCalmChecks)
    throw SceneError(fmt::format("{}: [fill] settle_max_s = {}: the bed did not settle (kinetic energy per grain {:.3g} J, "
                                 "target {:.3g} J): raise settle_max_s", s.file, s.fill.settle_max_s, ke_per_grain,
                                 s.fill.settle_ke_per_grain_j));
  if (top + r_max > lid_z)
    throw SceneError(fmt::format("{}: [grains] count = {}: the settled bed reaches z = {:.4g} m, above the lid at {:.4g} m: "
                                 "too many grains for this container", s.file, s.grains.count, top + r_max, lid_z));
  if (progress)
    progress(fmt::format("fill: settled at t = {:.3f} s (kinetic energy per grain {:.3g} J, top of the bed {:.4g} m)",
                         e.time_s(), ke_per_grain, top + r_max));
  // the filled bed, at rest: the clock restarts with the vibration
  GrainState settled = e.grains();
  for (std::size_t i = 0; i < settled.size(); ++i) {
    settled.vx[i] = settled.vy[i] = settled.vz[i] = 0;
    settled.wx[i] = settled.wy[i] = settled.wz[i] = 0;
  }
  World out = make_world(s, std::move(settled), 0.0);
  // the bed settled around the blade where the pour left it
  if (out.blade) out.blade->set_state(w.blade->theta(), s.blade->initial_omega_rad_s);
  return out;
}

World initial_world(const Scene& s, const InitialGrains& initial, const ProgressFn& progress, const StopFn& stop) {
  if (initial.grains.empty()) return fill(s, progress, stop);
  World w = make_world(s, explicit_grains(s, initial), initial.time_s);
  // a saved bed settled around the blade where the file says it is
  if (w.blade && initial.blade) w.blade->set_state(initial.blade->theta_rad, initial.blade->omega_rad_s);
  return w;
}

}  // namespace vd
