// A scene file parsed into plain configuration, checked at the boundary.
//
// Everything the engine needs but the grains a scene may name from a file
// (tools/initial_grains.hpp) is here, in SI units, after validation: a Scene that exists is
// runnable. Parsing never half-succeeds: bad input throws SceneError with a message that
// names the file, the key and the allowed range, before anything is computed or written.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "kernel/hertz_mindlin.hpp"
#include "kernel/vec3.hpp"

namespace vd {

struct SceneError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct MaterialDef {
  double youngs_modulus_pa = 0;
  double poisson_ratio = 0;
};

struct ContainerDef {          // funnel-floored cylinder with a flat lid (docs/physics.md: the scene)
  double radius_m = 0.045;
  double height_m = 0.047;     // inner height on the axis, apex to lid
  double funnel_depth_m = 0.0127;
  std::string material;
};

// The free-turning probe (docs/physics.md: the scene): a box centred on the container's axis, fixed in
// the lab frame (it does not vibrate), turning about z.
struct BladeDef {
  double z_bottom_m = 0;       // lower edge above the funnel's apex
  double length_m = 0.035;     // along the blade, through the axis
  double thickness_m = 0.006;
  double height_m = 0.015;
  double moment_of_inertia_kg_m2 = 3.53e-7;
  std::string material;        // default: the container's
  double initial_omega_rad_s = 0;
  double initial_theta_rad = 0;  // the angle explicit grains were placed around
  // an initial_state file's blade state, when it has one, replaces both initial values
};

struct GrainsDef {
  int count = 0;
  double diameter_m = 0;       // mean diameter if polydisperse
  double density_kg_m3 = 0;
  std::string material;
  // discrete Gaussian diameter distribution: `components` values, std = fraction * mean
  double diameter_std_fraction = 0;
  int diameter_components = 1;
  std::string initial_csv;     // explicit positions (and optionally velocities, spins, diameters)
  std::string initial_state;   // an HDF5 file written by `vibrodem fill` or `vibrodem run`
  // with either, count is the file's (0 when the scene omits it): tools/initial_grains.hpp reads it
};

// [observers]: what the run measures while it goes (observables/observer_set.hpp)
struct ObserversDef {
  std::uint64_t sample_every_steps = 0;  // resolved by load_scene: default dt_sample = 1.35e-3 s
  std::uint64_t series_every_samples = 1; // time series written every k-th sample
  double snapshot_every_s = 10.0;        // grain snapshots (and the crystalline fraction)
  // groups: angles, probe, msd, spectra, covariance, displacements, bed, crystal; by default
  // all that apply (probe and covariance need a [blade])
  bool angles = true, probe = true, msd = true, spectra = true, covariance = true, displacements = true,
       bed = true, crystal = true;
  int heterogeneity_grains = 100;
  double crystal_cutoff_diameters = 1.4;
};

// [checkpoint]: exact-resume files written while the run goes
struct CheckpointDef {
  double every_s = 60.0;  // of simulated time
  std::string file;       // empty: the output's name + ".checkpoint"
};

struct FillDef {
  double settle_max_s = 1.5;           // give up (with an error) after this long
  double settle_ke_per_grain_j = 1e-7; // settled below this mean kinetic energy
};

// the smallest grain present, whose contacts are the shortest the step must resolve
struct SmallestGrain {
  double radius_m = 0, mass_kg = 0;
  std::string what;        // for messages: "[grains] diameter_m = 0.004", "explicit grain 7 (...)"
};

struct Scene {
  std::string file;        // path as given
  std::string text;        // the file's contents, stored with every output
  std::string name;
  std::uint64_t seed = 1;

  std::vector<std::string> material_names;   // index = material id
  std::vector<MaterialDef> materials;
  std::map<std::pair<int, int>, ContactCoefficients> contacts;  // ordered (lo, hi) ids

  std::optional<ContainerDef> container;
  std::optional<BladeDef> blade;
  double vibration_frequency_hz = 0;
  double vibration_amplitude_m = 0;
  GrainsDef grains;

  Vec3 gravity_m_s2{0, 0, -9.81};
  double dt_s = 1.35e-5;
  double duration_s = 1.0;
  SmallestGrain smallest;  // of [grains] and its distribution (explicit grains: InitialGrains)
  Collision collision = Collision::verlet;  // [time] collision
  double skin_m = 0.5e-3;
  int sort_every_builds = 20;
  double status_every_s = 5.0;   // wall-clock seconds between progress lines
  FillDef fill;
  ObserversDef observers;
  CheckpointDef checkpoint;

  int material_id(const std::string& n) const;
  const ContactCoefficients& contact(int a, int b) const;
  double gamma() const;          // peak acceleration of the vibration over |g|
  std::uint64_t steps() const;   // duration_s / dt_s, rounded
  // The scene at another time step, with the skin scaled by it when it grows, so that the
  // neighbour lists are rebuilt as many steps apart: with the skin held at 0.5 mm the
  // resolved scheme at 3 dt rebuilt every ~6 steps at N = 300, a third of its step
  // (bench/results: scaled, +15-19 % there, +5-8 % at N = 2600).
  Scene with_time_step(double new_dt_s) const;
};

// Reads and validates a scene; throws SceneError.
Scene load_scene(const std::string& path);
// the whole of a scene or sweep file: what is not a regular file (a FIFO would block, a
// device never end) or is larger than max_bytes is refused with a SceneError naming it
std::string read_input_file(const std::string& path, std::uintmax_t max_bytes = 1 << 20);
// the path of a file the scene names (an initial bed): relative paths are the scene file's
std::string scene_relative_path(const Scene& s, const std::string& p);

// Hertz's duration of a head-on impact at relative speed v_m_s of a pair of reduced radius
// and mass r_eff_m, m_eff_kg under the law's k_n (s), and that of two grains of size g of the
// scene's grain material: for the smallest, the shortest contact the step must resolve
double hertz_impact_time_s(double r_eff_m, double m_eff_kg, double kn_pa, double v_m_s);
double smallest_impact_time_s(const Scene& s, const SmallestGrain& g, double v_m_s);
// the speed of the vibrated floor, 2 pi nu A (0.1 m/s without vibration): a typical impact's
double floor_speed_m_s(const Scene& s);
// why the scene's step cannot resolve grains of size g ("" if it can): dt_s must be within
// their Rayleigh time, and an impact of two of them at the floor's speed must last 3 steps
std::string step_problem(const Scene& s, const SmallestGrain& g);
// the fastest speed (centre plus surface) whose impact of two grains of size g lasts 3 steps
double resolved_speed_limit_m_s(const Scene& s, const SmallestGrain& g);
// the steps per contact below which a grain-grain impact of the paper's weakly damped law
// may leave faster than it came, per scheme (tests/test_hard_cases.cpp, docs/physics.md)
double min_steps_per_contact(Collision c);
// the same for a scene's text, read as if it were the file `path` (relative paths, messages)
Scene load_scene_text(const std::string& text, const std::string& path);

// why the scene's sampling cannot serve its observers ("" if it can): the sample interval must
// fit a quarter of the run and the slow component's window
std::string sampling_problem(const Scene& s);

// Rayleigh time of a material for spheres of radius r (docs/physics.md: the scene)
double rayleigh_time_s(const MaterialDef& m, double radius_m, double density_kg_m3);

// grain diameters of the discrete Gaussian distribution: values and their weights
std::vector<std::pair<double, double>> diameter_distribution(const GrainsDef& g);

}  // namespace vd
