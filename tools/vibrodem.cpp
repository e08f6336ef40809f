// vibrodem: the command-line runner.
//
//   vibrodem run SCENE.toml [--out FILE.h5] [--threads K] [--duration-s T]
//   vibrodem fill SCENE.toml --out FILLED.h5
//   vibrodem check SCENE.toml
//
// Input errors are reported in one line naming file, key and allowed range, before any
// output exists; output is written to FILE.h5.part and renamed when complete.
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <thread>

#include "observables/bed_summary.hpp"
#include "observables/h5.hpp"
#include "tools/scene.hpp"
#include "tools/world.hpp"
#include "vibrodem_version.hpp"

namespace vd {
namespace {

using Clock = std::chrono::steady_clock;

void say(const std::string& line) {
  std::fputs((line + "\n").c_str(), stdout);
  std::fflush(stdout);
}

std::string human_seconds(double s) {
  if (!std::isfinite(s)) return "?";
  if (s < 120) return fmt::format("{:.0f} s", s);
  if (s < 7200) return fmt::format("{:.1f} min", s / 60);
  return fmt::format("{:.2f} h", s / 3600);
}

// what a scene implies, for `check` and the head of every run
void describe(const Scene& s) {
  const int gm = s.material_id(s.grains.material);
  const double r = s.grains.diameter_m / 2;
  const double m = s.grains.density_kg_m3 * M_PI / 6 * std::pow(s.grains.diameter_m, 3);
  const double t_r = rayleigh_time_s(s.materials[gm], r, s.grains.density_kg_m3);
  say(fmt::format("scene {} ({}){}", s.file, s.name.empty() ? "unnamed" : s.name,
                  s.container ? "" : ": open, no container"));
  say(fmt::format("  grains: N = {}, diameter {} m{}, mass {:.4g} kg, material {}", s.grains.count, s.grains.diameter_m,
                  s.grains.diameter_std_fraction > 0 ? fmt::format(" (std {:.0f} %, {} sizes)", 100 * s.grains.diameter_std_fraction, s.grains.diameter_components) : "",
                  m, s.grains.material));
  if (s.container) {
    const auto& c = *s.container;
    const double volume = M_PI * c.radius_m * c.radius_m * (c.height_m - 2 * c.funnel_depth_m / 3);
    say(fmt::format("  container: radius {} m, height {} m, funnel depth {} m, volume {:.1f} cm^3, {}",
                    c.radius_m, c.height_m, c.funnel_depth_m, volume * 1e6, c.material));
  }
  if (s.vibration_frequency_hz > 0)
    say(fmt::format("  vibration: nu = {} Hz, A = {:.4g} mm, Gamma = {:.3g}", s.vibration_frequency_hz,
                    s.vibration_amplitude_m * 1e3, s.gamma()));
  const double v_typ = s.vibration_frequency_hz > 0 ? 2 * M_PI * s.vibration_frequency_hz * s.vibration_amplitude_m : 0.1;
  const auto& gg = s.contact(gm, gm);
  const auto hertz_tc = [&](double r_eff, double m_eff, double kn) {
    const double xi = std::pow(5 * m_eff * v_typ * v_typ / (4 * kn * std::sqrt(r_eff)), 0.4);
    return 0.8 * std::beta(0.4, 0.5) * xi / v_typ;
  };
  const double tc_gg = hertz_tc(r / 2, m / 2, gg.kn_pa);
  say(fmt::format("  time: dt = {:.4g} s = {:.3f} t_Rayleigh (t_R = {:.4g} s), duration {} s = {} steps",
                  s.dt_s, s.dt_s / t_r, t_r, s.duration_s, s.steps()));
  std::string wall_tc;
  if (s.container) {
    const int cm = s.material_id(s.container->material);
    wall_tc = fmt::format(", grain-wall {:.3g} s ({:.1f} steps)", hertz_tc(r, m, s.contact(gm, cm).kn_pa),
                          hertz_tc(r, m, s.contact(gm, cm).kn_pa) / s.dt_s);
  }
  say(fmt::format("  Hertz contact duration at {:.3g} m/s: grain-grain {:.3g} s ({:.1f} steps){}", v_typ, tc_gg,
                  tc_gg / s.dt_s, wall_tc));
}

void write_output(const std::string& path, const Scene& s, const World& w, const std::vector<std::array<double, 5>>& series,
                  double loop_wall_s, std::uint64_t steps_run, double throughput) {
  const Engine& e = *w.engine;
  const std::string part = path + ".part";
  {
    h5::Handle f = h5::create_file(part);
    h5::write_attribute(f.id(), "creator", std::string("vibrodem"));
    h5::write_attribute(f.id(), "engine_version", std::string(VIBRODEM_VERSION));
    h5::write_attribute(f.id(), "scene_file", s.file);
    h5::write_attribute(f.id(), "scene_toml", s.text);
    write_state(f.id(), e.grains(), e.time_s(), e.step_index(), w.blade.get());
    h5::Handle run = h5::create_group(f.id(), "run");
    h5::write_attribute(run.id(), "steps", static_cast<std::int64_t>(steps_run));
    h5::write_attribute(run.id(), "dt_s", s.dt_s);
    h5::write_attribute(run.id(), "loop_wall_s", loop_wall_s);
    h5::write_attribute(run.id(), "grain_steps_per_s", throughput);
    h5::write_attribute(run.id(), "neighbor_list_builds", static_cast<std::int64_t>(e.counters().list_builds));
    std::vector<double> flat;
    for (const auto& row : series) flat.insert(flat.end(), row.begin(), row.end());
    h5::Handle ser = h5::create_group(f.id(), "series");
    h5::write_attribute(ser.id(), "columns", std::string("time_s, kinetic_translational_j, kinetic_rotational_j, mean_height_m (container frame), max_speed_m_s"));
    h5::write_dataset(ser.id(), "bed", flat, series.size(), 5);
  }
  std::filesystem::rename(part, path);
}

// a diverged run stops here, naming the first grain whose state is not finite
void stop_if_not_finite(const Engine& e) {
  const GrainState& g = e.grains();
  for (std::size_t i = 0; i < g.size(); ++i) {
    const double sum = g.x[i] + g.y[i] + g.z[i] + g.vx[i] + g.vy[i] + g.vz[i] + g.wx[i] + g.wy[i] + g.wz[i];
    if (!std::isfinite(sum))
      throw std::runtime_error(fmt::format("run: grain {} has a non-finite state at step {} (t = {:.6g} s): the run "
                                           "diverged, most likely a time step too large for the contact stiffness",
                                           g.id[i] + 1, e.step_index(), e.time_s()));
  }
}

int cmd_check(const std::string& scene_path) {
  const Scene s = load_scene(scene_path);
  describe(s);
  if (!s.explicit_grains.empty()) explicit_grains(s);  // overlaps and container
  say("scene is valid");
  return 0;
}

int cmd_fill(const std::string& scene_path, const std::string& out) {
  const Scene s = load_scene(scene_path);
  describe(s);
  World w = fill(s, say);
  const std::string part = out + ".part";
  {
    h5::Handle f = h5::create_file(part);
    h5::write_attribute(f.id(), "creator", std::string("vibrodem fill"));
    h5::write_attribute(f.id(), "engine_version", std::string(VIBRODEM_VERSION));
    h5::write_attribute(f.id(), "scene_toml", s.text);
    write_state(f.id(), w.engine->grains(), 0.0, 0, w.blade.get());
  }
  std::filesystem::rename(part, out);
  say(fmt::format("filled bed written to {} (use it with [grains] initial_state = \"{}\")", out, out));
  return 0;
}

int cmd_run(const std::string& scene_path, std::string out, int threads, double duration_override) {
  Scene s = load_scene(scene_path);
  if (duration_override > 0) s.duration_s = duration_override;
  if (out.empty()) out = std::filesystem::path(scene_path).stem().string() + ".h5";
  describe(s);
  World w = initial_world(s, say);
  Engine& e = *w.engine;
  e.set_threads(threads);
  const std::uint64_t steps = s.steps();
  const std::uint64_t sample_every = std::max<std::uint64_t>(1, std::llround(0.01 / s.dt_s));
  std::vector<std::array<double, 5>> series;
  const auto sample = [&] {
    const double z_c = w.walls ? w.walls->motion().offset_z(e.time_s()) : 0.0;
    const BedSummary b = summarize(e.grains(), s.gravity_m_s2.z, z_c);
    if (!std::isfinite(b.kinetic_translational_j + b.kinetic_rotational_j + b.mean_height_m)) stop_if_not_finite(e);
    series.push_back({e.time_s(), b.kinetic_translational_j, b.kinetic_rotational_j, b.mean_height_m, b.max_speed_m_s});
  };
  say(fmt::format("run: {} steps of {:.4g} s on {} thread{}", steps, s.dt_s, threads, threads > 1 ? "s" : ""));
  const auto t0 = Clock::now();
  auto last_status = t0;
  const double n = static_cast<double>(e.grains().size());
  sample();
  // the engine runs in chunks between samples: one OpenMP region per chunk, not per step
  for (std::uint64_t k = 0; k < steps;) {
    const std::uint64_t chunk = std::min(sample_every - k % sample_every, steps - k);
    e.run(chunk);
    k += chunk;
    if (k % sample_every == 0) sample();
    {
      const auto now = Clock::now();
      if (std::chrono::duration<double>(now - last_status).count() >= s.status_every_s || k == steps) {
        last_status = now;
        const double wall = std::chrono::duration<double>(now - t0).count();
        const double rate = n * static_cast<double>(k) / wall;
        say(fmt::format("  t = {:.4f} s ({:.1f} %) | wall {} | ETA {} | {:.3g} grain-steps/s | contacts: {} grain-grain, {} wall",
                        e.time_s(), 100.0 * k / steps, human_seconds(wall), human_seconds((steps - k) * n / rate), rate,
                        e.counters().pair_contacts_last_step, w.walls ? w.walls->contacts_last_step() : 0));
      }
    }
  }
  const double loop_s = std::chrono::duration<double>(Clock::now() - t0).count();
  const double throughput = n * static_cast<double>(steps) / loop_s;
  stop_if_not_finite(e);
  write_output(out, s, w, series, loop_s, steps, throughput);
  const double z_c = w.walls ? w.walls->motion().offset_z(e.time_s()) : 0.0;
  const BedSummary b = summarize(e.grains(), s.gravity_m_s2.z, z_c);
  say("summary:");
  say(fmt::format("  simulated {:.4g} s in {} steps, wall {:.2f} s", s.duration_s, steps, loop_s));
  say(fmt::format("  throughput: {:.4g} grain-steps/s ({:.0f} steps/s, N = {})", throughput, steps / loop_s, e.grains().size()));
  say(fmt::format("  bed at the end: mean height {:.4g} mm above the apex, kinetic energy per grain {:.3g} J translational, {:.3g} J rotational",
                  b.mean_height_m * 1e3, b.kinetic_translational_j / n, b.kinetic_rotational_j / n));
  if (w.blade)
    say(fmt::format("  blade: theta = {:.4g} rad, omega = {:.4g} rad/s", w.blade->theta(), w.blade->omega()));
  say(fmt::format("  neighbour-list builds {}, Morton sorts {}", e.counters().list_builds, e.counters().sorts));
  say(fmt::format("  output: {}", out));
  return 0;
}

}  // namespace
}  // namespace vd

int main(int argc, char** argv) {
  CLI::App app{"vibrodem " VIBRODEM_VERSION ": discrete-element engine for vibrated granular media"};
  app.require_subcommand(1);
  std::string scene, out;
  int threads = 1;
  double duration = 0;

  auto* run = app.add_subcommand("run", "fill (or load) the scene's bed and run it; writes FILE.h5");
  run->add_option("scene", scene, "scene file (TOML)")->required()->check(CLI::ExistingFile);
  run->add_option("--out", out, "output file (default: SCENE's name with .h5, in the current directory)");
  run->add_option("--threads", threads, "threads for the time loop (results are identical for 1 and 2)")->check(CLI::Range(1, vd::kPartitions));
  run->add_option("--duration-s", duration, "simulated time in s, overriding [time] duration_s")->check(CLI::PositiveNumber);

  auto* fill = app.add_subcommand("fill", "pour and settle the scene's grains; writes the bed for [grains] initial_state");
  fill->add_option("scene", scene, "scene file (TOML)")->required()->check(CLI::ExistingFile);
  fill->add_option("--out", out, "output file")->required();

  auto* check = app.add_subcommand("check", "validate a scene and print what it implies");
  check->add_option("scene", scene, "scene file (TOML)")->required()->check(CLI::ExistingFile);

  CLI11_PARSE(app, argc, argv);
  try {
    if (*run) return vd::cmd_run(scene, out, threads, duration);
    if (*fill) return vd::cmd_fill(scene, out);
    if (*check) return vd::cmd_check(scene);
  } catch (const vd::SceneError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
