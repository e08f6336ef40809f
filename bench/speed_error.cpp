// Speed against error: for both collision schemes (verlet, resolved) and time steps of 0.5,
// 1, 2 and 3 times the paper's 1.35e-5 s, the throughput of the engine next to
//   (a) the two-body errors against the converged integration of the same law, over 16
//       onset phases (tests/phase_impacts.hpp): grain-grain 1 - e at 0.1 and 0.5 m/s (mean,
//       the bias a bed feels, and largest), grain-wall at 0.1 m/s, contact time at 0.1 m/s;
//   (b) the energy budget of the vibrated bed: its closure |d(KE + PE) - contact work - wall
//       work| over the wall work (see EnergyLedger), and the drift of the dissipation rate
//       against the dt/4 reference;
//   (c) the drift of the bed's time-averaged observables (kinetic energy per grain, mean
//       height, packing fraction) against a dt/4 reference run from the same state, with
//       the reference's own statistical error (batch means) to read them against.
// The reference is Verlet at dt/4. All in double precision: single precision is used
// nowhere in the engine.
//
//   speed_error [--scene FILE] [--average-s T] [--threads K] [--csv FILE]
// prints a Markdown table; the CSV feeds bench/plot_speed_error.py.
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>

#include "tests/phase_impacts.hpp"
#include "tools/scene.hpp"
#include "tools/world.hpp"

namespace vd {
namespace {

using testing::grain_grain;
using testing::grain_wall;
using testing::kDiameter;

double pair_overlap(const Engine& e) {
  const auto& g = e.grains();
  return g.radius_m[0] + g.radius_m[1] -
         std::sqrt(std::pow(g.x[0] - g.x[1], 2) + std::pow(g.y[0] - g.y[1], 2) + std::pow(g.z[0] - g.z[1], 2));
}

struct TwoBody {
  testing::PhaseErrors pair_01, pair_05, wall_01;
  double pair_tc_err_01;
};

TwoBody two_body_errors(double dt, Collision scheme) {
  TwoBody out{};
  out.pair_01 = testing::restitution_errors(0.1, dt, scheme, false);
  out.pair_05 = testing::restitution_errors(0.5, dt, scheme, false);
  out.wall_01 = testing::restitution_errors(0.1, dt, scheme, true);
  const double v = 0.1, m = testing::grain_mass();
  const auto ref = testing::reference_head_on(v, kDiameter / 4, m / 2, 153e6, 3e4);
  Engine e = testing::pair_at_phase(v, dt, scheme, 0.5);
  const auto r = testing::run_impact(e, [&] { return pair_overlap(e); }, static_cast<int>(0.01 / dt));
  out.pair_tc_err_01 = r.contact_time_s / ref.contact_time_s - 1;
  return out;
}

double kinetic_plus_potential(const Engine& e) {
  const GrainState& g = e.grains();
  double sum = e.boundary_kinetic_energy_j();
  for (std::size_t i = 0; i < g.size(); ++i) {
    sum += 0.5 * g.mass_kg[i] * (g.vx[i] * g.vx[i] + g.vy[i] * g.vy[i] + g.vz[i] * g.vz[i]);
    sum += 0.5 / g.inv_inertia[i] * (g.wx[i] * g.wx[i] + g.wy[i] * g.wy[i] + g.wz[i] * g.wz[i]);
    sum -= g.mass_kg[i] * e.settings().gravity_m_s2.z * g.z[i];
  }
  return sum;
}

// packing fraction: the grains' volume over the container's volume below the bed height
// h = 2 <z> (container frame, from the funnel's apex): the bed as a uniform layer of twice
// its mean height
double packing_fraction(const GrainState& g, const ContainerDef& c, double mean_height) {
  double vg = 0;
  for (std::size_t i = 0; i < g.size(); ++i) vg += 4.0 / 3.0 * M_PI * std::pow(g.radius_m[i], 3);
  const double h = 2 * mean_height, d = c.funnel_depth_m, R = c.radius_m;
  // below height h: the cone region z in [s r, h] for r < R, s = d / R
  const double vol = h >= d ? M_PI * R * R * (h - 2 * d / 3) : M_PI * std::pow(h * R / d, 2) * h / 3;
  return vg / vol;
}

struct BedRun {
  double throughput, closure, dissipation_w, ke, height, phi;
  double ke_err, height_err, phi_err;  // standard errors of the means (batch means)
};

BedRun run_bed(const Scene& s, const GrainState& start, double t0_s, double dt, Collision scheme, double average_s,
               int threads) {
  Scene scene = s;
  scene.dt_s = dt;
  scene.collision = scheme;
  World w = make_world(scene, start, t0_s);
  Engine& e = *w.engine;
  e.set_threads(threads);
  e.compute_forces();
  const double e0 = kinetic_plus_potential(e);
  const EnergyLedger l0 = e.energy();
  const std::uint64_t steps = std::llround(average_s / dt);
  const std::uint64_t sample = std::max<std::uint64_t>(1, std::llround(1e-3 / dt));  // every ms
  constexpr int kBatches = 10;
  std::vector<double> ke_b(kBatches, 0), h_b(kBatches, 0), phi_b(kBatches, 0);
  std::vector<int> count(kBatches, 0);
  const auto t_start = std::chrono::steady_clock::now();
  for (std::uint64_t k = 0; k < steps; k += sample) {
    e.run(std::min(sample, steps - k));
    const GrainState& g = e.grains();
    const double z_c = w.walls->motion().offset_z(e.time_s());
    double ke = 0, h = 0;
    for (std::size_t i = 0; i < g.size(); ++i) {
      ke += 0.5 * g.mass_kg[i] * (g.vx[i] * g.vx[i] + g.vy[i] * g.vy[i] + g.vz[i] * g.vz[i]);
      h += g.z[i] - z_c;
    }
    ke /= g.size();
    h /= g.size();
    const int b = std::min<int>(kBatches - 1, static_cast<int>(kBatches * k / steps));
    ke_b[b] += ke; h_b[b] += h; phi_b[b] += packing_fraction(g, *s.container, h); ++count[b];
  }
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  const EnergyLedger l = e.energy();
  BedRun r{};
  r.throughput = static_cast<double>(e.grains().size()) * steps / wall_s;
  const double flowed = l.wall_work_j - l0.wall_work_j;
  r.closure = std::abs(kinetic_plus_potential(e) - e0 - (l.contact_work_j - l0.contact_work_j) - flowed) / flowed;
  r.dissipation_w = (-(l.contact_work_j - l0.contact_work_j) - (l.elastic_j - l0.elastic_j)) / average_s;
  const auto mean_and_error = [&](const std::vector<double>& sums, double& mean, double& err) {
    std::vector<double> m(kBatches);
    mean = 0;
    for (int b = 0; b < kBatches; ++b) { m[b] = sums[b] / count[b]; mean += m[b] / kBatches; }
    double var = 0;
    for (int b = 0; b < kBatches; ++b) var += (m[b] - mean) * (m[b] - mean) / (kBatches - 1);
    err = std::sqrt(var / kBatches);
  };
  mean_and_error(ke_b, r.ke, r.ke_err);
  mean_and_error(h_b, r.height, r.height_err);
  mean_and_error(phi_b, r.phi, r.phi_err);
  return r;
}

}  // namespace
}  // namespace vd

int main(int argc, char** argv) {
  CLI::App app{"speed against error of vibrodem over the time step"};
  std::string scene_path = std::string(VD_SOURCE_DIR) + "/scenes/paper/blade-free_N2600_G39.8.toml";
  std::string csv_path = "speed_error.csv";
  double average_s = 1.0;
  int threads = 2;
  app.add_option("--scene", scene_path, "scene of the bed")->check(CLI::ExistingFile);
  app.add_option("--average-s", average_s, "simulated time averaged at each dt")->check(CLI::PositiveNumber);
  app.add_option("--threads", threads, "threads")->check(CLI::Range(1, vd::kPartitions));
  app.add_option("--csv", csv_path, "CSV output");
  CLI11_PARSE(app, argc, argv);
  using namespace vd;
  const Scene s = load_scene(scene_path);
  // one fluidized state for every run: filled, then 0.5 s of vibration at the paper's dt
  World w = fill(s, nullptr);
  w.engine->set_threads(threads);
  w.engine->run(std::llround(0.5 / s.dt_s));
  const GrainState start = w.engine->grains();
  const double t0 = w.engine->time_s();
  const double base = 1.35e-5;
  const BedRun ref = run_bed(s, start, t0, base / 4, Collision::verlet, average_s, threads);
  std::printf("# speed against error, %s, N = %zu, Gamma = %.3g, %d threads, averages over %.3g s (reference dt/4 = %.4g s)\n",
              s.name.c_str(), start.size(), s.gamma(), threads, average_s, base / 4);
  std::printf("# reference: KE/grain %.5g +- %.2g J, mean height %.5g +- %.2g mm, packing %.5g +- %.2g, dissipation %.4g W\n",
              ref.ke, ref.ke_err, ref.height * 1e3, ref.height_err * 1e3, ref.phi, ref.phi_err, ref.dissipation_w);
  std::printf("| scheme | dt / 1.35e-5 s | grain-steps/s | simulated s per hour | 1-e error gg 0.1 m/s: mean / max | gg 0.5 m/s: mean / max | gw 0.1 m/s: mean / max | t_c error gg | energy closure | dissipation drift | KE drift | height drift | packing drift |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  std::ofstream csv(csv_path);
  csv << "scheme,dt_factor,dt_s,grain_steps_per_s,sim_s_per_hour,pair_e_err_01_mean,pair_e_err_01_max,pair_e_err_05_mean,"
         "pair_e_err_05_max,wall_e_err_01_mean,wall_e_err_01_max,pair_tc_err_01,closure,dissipation_drift,ke_drift,"
         "height_drift,phi_drift,ke_sem,height_sem,phi_sem\n";
  for (const Collision scheme : {Collision::verlet, Collision::resolved}) {
    const char* name = scheme == Collision::resolved ? "resolved" : "verlet";
    for (double f : {0.5, 1.0, 2.0, 3.0}) {
      const double dt = base * f;
      const TwoBody tb = two_body_errors(dt, scheme);
      const BedRun r = run_bed(s, start, t0, dt, scheme, average_s, threads);
      const double sim_per_hour = r.throughput * dt / start.size() * 3600;
      const double dke = r.ke / ref.ke - 1, dh = r.height / ref.height - 1, dphi = r.phi / ref.phi - 1;
      const double ddiss = r.dissipation_w / ref.dissipation_w - 1;
      // 1 - e errors: e_ref - e
      std::printf("| %s | %.1f | %.3g | %.0f | %+.1e / %.1e | %+.1e / %.1e | %+.1e / %.1e | %+.2e | %.2e | %+.2e | %+.2e (+-%.1e) | "
                  "%+.2e (+-%.1e) | %+.2e (+-%.1e) |\n", name, f, r.throughput, sim_per_hour,
                  -tb.pair_01.mean, tb.pair_01.max_abs, -tb.pair_05.mean, tb.pair_05.max_abs, -tb.wall_01.mean,
                  tb.wall_01.max_abs, tb.pair_tc_err_01, r.closure, ddiss, dke, r.ke_err / ref.ke, dh,
                  r.height_err / ref.height, dphi, r.phi_err / ref.phi);
      std::fflush(stdout);
      csv << fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n", name, f, dt, r.throughput, sim_per_hour,
                         -tb.pair_01.mean, tb.pair_01.max_abs, -tb.pair_05.mean, tb.pair_05.max_abs, -tb.wall_01.mean,
                         tb.wall_01.max_abs, tb.pair_tc_err_01, r.closure, ddiss, dke, dh, dphi, r.ke_err / ref.ke,
                         r.height_err / ref.height, r.phi_err / ref.phi);
    }
  }
  std::printf("(1-e error: the error of 1 - e, i.e. e_ref - e, mean and largest |.| over 16 onset phases; drifts relative to the dt/4 reference, with the reference's\n"
              " standard error of the mean beside them; closure relative to the work done by the walls.)\n");
  return 0;
}
