// Speed against error: for both collision schemes (verlet, resolved) and time steps of 0.5,
// 1, 2 and 3 times the paper's 1.35e-5 s, the throughput of the engine next to
//   (a) the two-body errors against the converged integration of the same law, over 16
//       onset phases (scenarios/phase_impacts.hpp): grain-grain 1 - e at 0.1 and 0.5 m/s (mean,
//       the bias a bed feels, and largest), grain-wall at 0.1 m/s, contact time at 0.1 m/s;
//       the kinetic energy a grain leaves the vibrating floor with (0.3 m/s, over the floor's
//       phases) and the loss of an oblique grain-grain impact (0.1 m/s, 20 degrees; and over
//       impact parameters, uniform in b^2, as in a gas), all relative, against the converged
//       outcome; and the kinetic energy out of a three-body
//       chain (a grain falling at 0.1 m/s onto one resting on the floor), where the resolved
//       scheme's held other forces lag;
//   (b) the energy budget of the vibrated bed: its closure |d(KE + PE) - contact work - wall
//       work| over the wall work (see EnergyLedger), and the drift of the dissipation rate
//       against the dt/4 reference;
//   (c) the drift of the bed's time-averaged observables (kinetic energy per grain, mean
//       height, packing fraction; in a scene with the blade, the probe's mean squared
//       angular velocity, its temperature, and the mean square of its change over one
//       sampling interval, its kicks) against a dt/4 reference run from the same state (the
//       blade's angle and rate with the grains). The bed
//       is chaotic: a run at another dt, or with another order of summation, is another
//       trajectory, and a few seconds of averaging leave percent-level differences that are
//       not time-step errors. So the drifts are the mean over --starts independent starting
//       states (1 s of vibration apart) of each run against the reference from its own
//       state, with the standard error of that mean from their scatter (with one start, the
//       reference's batch-means error, which underestimates it).
// The reference is Verlet at dt/4. All in double precision: single precision is used
// nowhere in the engine.
//
//   speed_error [--scene FILE] [--average-s T] [--starts S] [--threads K] [--runs verlet:1 resolved:2 ...] [--csv FILE]
// prints a Markdown table, and under it, when the runs include verlet:1 and there are two
// starts or more, each run's drifts minus Verlet-at-dt's, paired by start; the CSV feeds
// bench/plot_speed_error.py.
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "scenarios/phase_impacts.hpp"
#include "tools/runner.hpp"
#include "tools/scene.hpp"
#include "tools/world.hpp"

namespace vd {
namespace {

using scenarios::grain_grain;
using scenarios::grain_wall;
using scenarios::kDiameter;
using scenarios::pair_overlap;


struct TwoBody {
  scenarios::PhaseErrors pair_01, pair_05, wall_01, floor_03, oblique_20, oblique_b2, chain_01;
  double pair_tc_err_01;
};

TwoBody two_body_errors(double dt, Collision scheme) {
  TwoBody out{};
  out.pair_01 = scenarios::restitution_errors(0.1, dt, scheme, false);
  out.pair_05 = scenarios::restitution_errors(0.5, dt, scheme, false);
  out.wall_01 = scenarios::restitution_errors(0.1, dt, scheme, true);
  static const std::vector<double> floor_ref = scenarios::floor_bounce_references(0.3, scenarios::kPaperFloor);
  out.floor_03 = scenarios::floor_bounce_errors(0.3, dt, scheme, scenarios::kPaperFloor, floor_ref);
  out.oblique_20 = scenarios::oblique_loss_errors(0.1, 20 * M_PI / 180, dt, scheme, false);
  out.oblique_b2 = scenarios::oblique_loss_over_impact_parameters(0.1, dt, scheme, false);
  out.chain_01 = scenarios::chain_errors(0.1, dt, scheme);
  const double v = 0.1, m = scenarios::grain_mass();
  const auto ref = scenarios::reference_head_on(v, kDiameter / 4, m / 2, 153e6, 3e4);
  Engine e = scenarios::pair_at_phase(v, dt, scheme, 0.5);
  const auto r = scenarios::run_impact(e, [&] { return pair_overlap(e); }, static_cast<int>(0.01 / dt));
  out.pair_tc_err_01 = r.contact_time_s / ref.contact_time_s - 1;
  return out;
}

double kinetic_plus_potential(const Engine& e) {
  const GrainState& g = e.grains();
  double sum = e.boundary_kinetic_energy_j() + kinetic_energy_j(g);
  for (std::size_t i = 0; i < g.size(); ++i) sum -= g.mass_kg[i] * e.settings().gravity_m_s2.z * g.z[i];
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

// the mean of v and its standard error (from the scatter of the values)
std::pair<double, double> mean_and_sem(const std::vector<double>& v) {
  double m = 0, var = 0;
  for (double x : v) m += x / v.size();
  for (double x : v) var += (x - m) * (x - m) / std::max<std::size_t>(1, v.size() - 1);
  return {m, std::sqrt(var / v.size())};
}

struct BedRun {
  double throughput, closure, dissipation_w, ke, height, phi;
  double ke_err, height_err, phi_err;  // standard errors of the means (batch means)
  // the blade's mean squared angular velocity (rad^2/s^2), and the mean square of its change
  // over a sampling interval (kSampleS): the slow temperature of the probe and the fast
  // kicks the grains give it
  double blade_w2 = 0, blade_w2_err = 0, blade_kick2 = 0, blade_kick2_err = 0;
};

// The bed is sampled every 72 steps of 1.35e-5 s, a whole number of steps at every dt
// factor of the report (1/4 ... 4 but 2.5 and 3.5): the runs then sample at the same times,
// and the blade's change over one interval is over the same lag in all.
constexpr double kSampleS = 72 * 1.35e-5;

// a starting state: the grains and, in a scene with a blade, its angle and angular velocity
struct BedState {
  GrainState grains;
  double t0_s = 0;
  double blade_theta_rad = 0, blade_omega_rad_s = 0;
};

BedRun run_bed(const Scene& s, const BedState& start, double dt, Collision scheme, double average_s, int threads) {
  Scene scene = s.with_time_step(dt);
  scene.collision = scheme;
  World w = make_world(scene, start.grains, start.t0_s);
  if (w.blade) w.blade->set_state(start.blade_theta_rad, start.blade_omega_rad_s);
  Engine& e = *w.engine;
  e.set_threads(threads);
  e.compute_forces();
  const double e0 = kinetic_plus_potential(e);
  const EnergyLedger l0 = e.energy();
  const std::uint64_t steps = std::llround(average_s / dt);
  const std::uint64_t sample = std::max<std::uint64_t>(1, std::llround(kSampleS / dt));
  constexpr int kBatches = 10;
  std::vector<double> ke_b(kBatches, 0), h_b(kBatches, 0), phi_b(kBatches, 0), w2_b(kBatches, 0), kick2_b(kBatches, 0);
  double omega_before = w.blade ? w.blade->omega() : 0.0;
  std::vector<int> count(kBatches, 0);
  const auto t_start = std::chrono::steady_clock::now();
  for (std::uint64_t k = 0; k < steps; k += sample) {
    e.run(std::min(sample, steps - k));
    const GrainState& g = e.grains();
    const double z_c = w.walls->motion().offset_z(e.time_s());
    double ke = 0, h = 0;
    for (std::size_t i = 0; i < g.size(); ++i) {
      ke += translational_energy_j(g, i);
      h += g.z[i] - z_c;
    }
    ke /= g.size();
    h /= g.size();
    const int b = std::min<int>(kBatches - 1, static_cast<int>(kBatches * k / steps));
    ke_b[b] += ke; h_b[b] += h; phi_b[b] += packing_fraction(g, *s.container, h); ++count[b];
    if (w.blade) {
      const double omega = w.blade->omega();
      w2_b[b] += omega * omega;
      kick2_b[b] += (omega - omega_before) * (omega - omega_before);
      omega_before = omega;
    }
  }
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  const EnergyLedger l = e.energy();
  BedRun r{};
  r.throughput = static_cast<double>(e.grains().size()) * steps / wall_s;
  const double flowed = l.wall_work_j - l0.wall_work_j;
  r.closure = std::abs(kinetic_plus_potential(e) - e0 - (l.contact_work_j - l0.contact_work_j) - flowed) / flowed;
  r.dissipation_w = (-(l.contact_work_j - l0.contact_work_j) - (l.elastic_j - l0.elastic_j)) / average_s;
  // batch means
  const auto batch_means = [&](const std::vector<double>& sums) {
    std::vector<double> m(kBatches);
    for (int b = 0; b < kBatches; ++b) m[b] = sums[b] / count[b];
    return mean_and_sem(m);
  };
  std::tie(r.ke, r.ke_err) = batch_means(ke_b);
  std::tie(r.height, r.height_err) = batch_means(h_b);
  std::tie(r.phi, r.phi_err) = batch_means(phi_b);
  if (w.blade) {
    std::tie(r.blade_w2, r.blade_w2_err) = batch_means(w2_b);
    std::tie(r.blade_kick2, r.blade_kick2_err) = batch_means(kick2_b);
  }
  return r;
}

// A line on stderr after each bed run: the report takes up to half an hour, nearly all of it
// in the bed runs. The ETA assumes every step costs the same, which the reference's (more,
// cheaper steps) and the resolved scheme's (costlier steps) bend either way.
class Progress {
 public:
  explicit Progress(double total_steps) : total_steps_(total_steps) {}
  void done(double steps, const std::string& what) {
    done_steps_ += steps;
    const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
    fmt::print(stderr, "speed_error: {} | {:.0f} % of the steps | wall {} | ETA {}\n", what, 100 * done_steps_ / total_steps_,
               human_seconds(wall_s), human_seconds(wall_s * std::max(0.0, total_steps_ - done_steps_) / done_steps_));
  }

 private:
  double total_steps_, done_steps_ = 0;
  std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
};

// each run's drifts start by start, for the paired differences below
struct StartDrifts {
  std::string scheme;
  double dt_factor;
  std::vector<double> ke, height, phi, w2, kick2;
};

// Whether a step holds at LAMMPS's error is a difference between two runs' drifts. Both
// drift against the same reference from the same start, so the reference's scatter over the
// starts cancels in the difference taken start by start; what is left is the two runs' own.
void print_paired(const std::vector<StartDrifts>& by_start, bool blade) {
  const auto base = std::find_if(by_start.begin(), by_start.end(),
                                 [](const StartDrifts& d) { return d.scheme == "verlet" && d.dt_factor == 1.0; });
  if (base == by_start.end() || base->ke.size() < 2 || by_start.size() < 2) return;
  // the heights drift by hundredths of a per cent, the rest by tenths or more
  const auto paired = [](const std::vector<double>& a, const std::vector<double>& b, int decimals = 2) {
    std::vector<double> d(a.size());
    for (std::size_t k = 0; k < a.size(); ++k) d[k] = a[k] - b[k];
    const auto [m, e] = mean_and_sem(d);
    return fmt::format("{:+.{}f} +- {:.{}f} %", 100 * m, decimals, 100 * e, decimals);
  };
  fmt::print("\nminus Verlet at dt (LAMMPS's scheme and step), paired by start over {} starts:\n\n", base->ke.size());
  fmt::print("| scheme | dt / 1.35e-5 s | KE drift | height drift | packing drift |{}\n", blade ? " blade <w^2> drift | blade <dw^2> drift |" : "");
  fmt::print("|---|---|---|---|---|{}\n", blade ? "---|---|" : "");
  for (const StartDrifts& d : by_start) {
    if (&d == &*base) continue;
    fmt::print("| {} | {:g} | {} | {} | {} |", d.scheme, d.dt_factor, paired(d.ke, base->ke), paired(d.height, base->height, 3), paired(d.phi, base->phi, 3));
    if (blade) fmt::print(" {} | {} |", paired(d.w2, base->w2), paired(d.kick2, base->kick2));
    fmt::print("\n");
  }
  fmt::print("\n");
  std::fflush(stdout);
}

}  // namespace
}  // namespace vd

int main(int argc, char** argv) {
  CLI::App app{"speed against error of vibrodem over the time step"};
  std::string scene_path = std::string(VD_SOURCE_DIR) + "/scenes/paper/blade-free_N2600_G39.8.toml";
  std::string csv_path = "speed_error.csv";
  double average_s = 1.0;
  int threads = 2, starts = 1;
  app.add_option("--scene", scene_path, "scene of the bed")->check(CLI::ExistingFile);
  // ten batches of samples ~1 ms apart (kSampleS): below ~20 ms a batch can be empty and its mean NaN
  app.add_option("--average-s", average_s, "simulated time averaged at each dt")->check(CLI::Range(0.02, 3600.0));
  app.add_option("--starts", starts, "independent starting states the bed drifts are averaged over")->check(CLI::Range(1, 100));
  app.add_option("--threads", threads, "threads")->check(CLI::Range(1, vd::kPartitions));
  app.add_option("--csv", csv_path, "CSV output (and each start's drifts in FILE_starts.csv)");
  std::vector<std::string> runs = {"verlet:0.5", "verlet:1", "verlet:2", "verlet:3",
                                   "resolved:0.5", "resolved:1", "resolved:2", "resolved:3"};
  app.add_option("--runs", runs, "scheme:dt-factor pairs to measure (dt in units of 1.35e-5 s)")
      ->check([](const std::string& r) -> std::string {
        const auto colon = r.find(':');
        const std::string scheme = r.substr(0, colon);
        if (colon == std::string::npos || (scheme != "verlet" && scheme != "resolved"))
          return "'" + r + "': expected verlet:F or resolved:F";
        try {
          const double f = std::stod(r.substr(colon + 1));
          if (!(f >= 0.25 && f <= 4)) return "'" + r + "': the dt factor must be in [0.25, 4]";
        } catch (const std::exception&) {
          return "'" + r + "': the dt factor is not a number";
        }
        return "";
      });
  CLI11_PARSE(app, argc, argv);
  using namespace vd;
  const Scene s = load_scene(scene_path);
  // fluidized states: filled, then 0.5 s of vibration at the paper's dt, and 1 s more
  // between one start and the next
  struct Start {
    BedState state;
    BedRun ref;
  };
  std::vector<Start> start;
  const double base = 1.35e-5;
  constexpr double kFirstVibrateS = 0.5, kBetweenStartsS = 1.0;
  double total_steps = (kFirstVibrateS + (starts - 1) * kBetweenStartsS) / s.dt_s + starts * average_s / (base / 4);
  // the --runs pairs, checked above
  const auto factor_of = [](const std::string& run) { return std::stod(run.substr(run.find(':') + 1)); };
  for (const std::string& run : runs) total_steps += starts * average_s / (base * factor_of(run));
  Progress progress(total_steps);
  World w = fill(s, nullptr);
  w.engine->set_threads(threads);
  for (int k = 0; k < starts; ++k) {
    const double vibrate_s = k == 0 ? kFirstVibrateS : kBetweenStartsS;
    w.engine->run(std::llround(vibrate_s / s.dt_s));
    BedState state{w.engine->grains(), w.engine->time_s()};
    if (w.blade) {
      state.blade_theta_rad = w.blade->theta();
      state.blade_omega_rad_s = w.blade->omega();
    }
    start.push_back({std::move(state), {}});
    start.back().ref = run_bed(s, start.back().state, base / 4, Collision::verlet, average_s, threads);
    progress.done(vibrate_s / s.dt_s + average_s / (base / 4), fmt::format("start {} / {} and its reference", k + 1, starts));
  }
  const bool blade = s.blade.has_value();
  const std::size_t n = start[0].state.grains.size();
  std::vector<double> ref_ke, ref_h, ref_phi, ref_diss, ref_w2, ref_kick2;
  for (const Start& st : start) {
    ref_ke.push_back(st.ref.ke); ref_h.push_back(st.ref.height); ref_phi.push_back(st.ref.phi);
    ref_diss.push_back(st.ref.dissipation_w); ref_w2.push_back(st.ref.blade_w2);
    ref_kick2.push_back(st.ref.blade_kick2);
  }
  std::printf("# speed against error, %s, N = %zu, Gamma = %.3g, %d threads, averages over %.3g s from %d starting state%s (reference dt/4 = %.4g s)\n",
              s.name.c_str(), n, s.gamma(), threads, average_s, starts, starts > 1 ? "s" : "", base / 4);
  const auto [rke, rke_e] = mean_and_sem(ref_ke);
  const auto [rh, rh_e] = mean_and_sem(ref_h);
  const auto [rphi, rphi_e] = mean_and_sem(ref_phi);
  std::printf("# reference: KE/grain %.5g J, mean height %.5g mm, packing %.5g, dissipation %.4g W (means over the starts", rke,
              rh * 1e3, rphi, mean_and_sem(ref_diss).first);
  if (starts > 1) std::printf("; their spread as standard errors: %.2g J, %.2g mm, %.2g", rke_e, rh_e * 1e3, rphi_e);
  std::printf("); first start's batch-means errors %.2g J, %.2g mm, %.2g\n", start[0].ref.ke_err, start[0].ref.height_err * 1e3,
              start[0].ref.phi_err);
  if (blade) {
    const auto [rw2, rw2_e] = mean_and_sem(ref_w2);
    const auto [rk2, rk2_e] = mean_and_sem(ref_kick2);
    std::printf("# reference blade: mean squared angular velocity <w^2> %.4g rad^2/s^2, mean squared change over %.3g ms <dw^2> %.4g "
                "rad^2/s^2 (their spread over the starts as standard errors %.2g, %.2g; first start's batch-means errors %.2g, %.2g)\n",
                rw2, kSampleS * 1e3, rk2, rw2_e, rk2_e, start[0].ref.blade_w2_err, start[0].ref.blade_kick2_err);
  }
  std::printf("| scheme | dt / 1.35e-5 s | grain-steps/s | simulated s per hour | 1-e error gg 0.1 m/s: mean / max | gg 0.5 m/s: mean / max | gw 0.1 m/s: mean / max | floor KE out 0.3 m/s: mean / max | oblique loss gg 20 deg: mean / max | oblique loss gg over b^2: aggregate / worst angle | chain KE out 0.1 m/s: mean / max | t_c error gg | energy closure | dissipation drift | KE drift | height drift | packing drift |%s\n", blade ? " blade <w^2> drift | blade <dw^2> drift |" : "");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|%s\n", blade ? "---|---|" : "");
  std::ofstream csv(csv_path);
  // each start's drifts, for differences between runs paired by start (their reference's
  // scatter cancels): FILE_starts.csv beside FILE.csv
  const std::string starts_path = csv_path.substr(0, csv_path.rfind(".csv")) + "_starts.csv";
  std::ofstream starts_csv(starts_path);
  starts_csv << "scheme,dt_factor,start,ke_drift,height_drift,phi_drift,blade_w2_drift,blade_kick2_drift\n";
  csv << "scheme,dt_factor,dt_s,grain_steps_per_s,sim_s_per_hour,pair_e_err_01_mean,pair_e_err_01_max,pair_e_err_05_mean,"
         "pair_e_err_05_max,wall_e_err_01_mean,wall_e_err_01_max,floor_ke_err_03_mean,floor_ke_err_03_max,"
         "oblique_loss_err_20_mean,oblique_loss_err_20_max,oblique_loss_err_b2_mean,oblique_loss_err_b2_max,chain_ke_err_01_mean,chain_ke_err_01_max,pair_tc_err_01,closure,dissipation_drift,ke_drift,"
         "height_drift,phi_drift,ke_sem,height_sem,phi_sem,blade_w2_drift,blade_w2_sem,blade_kick2_drift,blade_kick2_sem\n";
  std::vector<StartDrifts> by_start;
  for (const std::string& run : runs) {
    const std::string name = run.substr(0, run.find(':'));
    const Collision scheme = name == "resolved" ? Collision::resolved : Collision::verlet;
    const double f = factor_of(run);
    {
      const double dt = base * f;
      const TwoBody tb = two_body_errors(dt, scheme);
      // each start against its own reference
      std::vector<double> throughput, closure, dke, dh, dphi, ddiss, dw2, dkick2;
      for (int k = 0; k < starts; ++k) {
        const Start& st = start[k];
        const BedRun r = run_bed(s, st.state, dt, scheme, average_s, threads);
        progress.done(average_s / dt, fmt::format("{} from start {} / {}", run, k + 1, starts));
        throughput.push_back(r.throughput);
        closure.push_back(r.closure);
        dke.push_back(r.ke / st.ref.ke - 1);
        dh.push_back(r.height / st.ref.height - 1);
        dphi.push_back(r.phi / st.ref.phi - 1);
        ddiss.push_back(r.dissipation_w / st.ref.dissipation_w - 1);
        if (blade) {
          dw2.push_back(r.blade_w2 / st.ref.blade_w2 - 1);
          dkick2.push_back(r.blade_kick2 / st.ref.blade_kick2 - 1);
        }
        starts_csv << fmt::format("{},{},{},{},{},{},{},{}\n", name, f, k + 1, dke.back(), dh.back(), dphi.back(),
                                  blade ? dw2.back() : 0.0, blade ? dkick2.back() : 0.0);
      }
      by_start.push_back({name, f, dke, dh, dphi, dw2, dkick2});
      const double speed = mean_and_sem(throughput).first;
      const double sim_per_hour = speed * dt / n * 3600;
      const double worst_closure = *std::max_element(closure.begin(), closure.end());
      // with one start, the reference's own batch-means error
      const auto drift = [&](const std::vector<double>& d, double batch_err) {
        const auto [m, e] = mean_and_sem(d);
        return std::pair{m, starts > 1 ? e : batch_err};
      };
      const auto [ke_m, ke_e] = drift(dke, start[0].ref.ke_err / start[0].ref.ke);
      const auto [h_m, h_e] = drift(dh, start[0].ref.height_err / start[0].ref.height);
      const auto [phi_m, phi_e] = drift(dphi, start[0].ref.phi_err / start[0].ref.phi);
      const double diss_m = mean_and_sem(ddiss).first;
      const auto [w2_m, w2_e] = blade ? drift(dw2, start[0].ref.blade_w2_err / start[0].ref.blade_w2) : std::pair{0.0, 0.0};
      const auto [k2_m, k2_e] = blade ? drift(dkick2, start[0].ref.blade_kick2_err / start[0].ref.blade_kick2) : std::pair{0.0, 0.0};
      // 1 - e errors: e_ref - e
      std::printf("| %s | %g | %.3g | %.0f | %+.1e / %.1e | %+.1e / %.1e | %+.1e / %.1e | %+.1e / %.1e | %+.1e / %.1e | %+.1e / %.1e | %+.1e / %.1e | %+.2e | %.2e | %+.2e | %+.2e (+-%.1e) | "
                  "%+.2e (+-%.1e) | %+.2e (+-%.1e) |", name.c_str(), f, speed, sim_per_hour,
                  -tb.pair_01.mean, tb.pair_01.max_abs, -tb.pair_05.mean, tb.pair_05.max_abs, -tb.wall_01.mean,
                  tb.wall_01.max_abs, tb.floor_03.mean, tb.floor_03.max_abs, tb.oblique_20.mean, tb.oblique_20.max_abs,
                  tb.oblique_b2.mean, tb.oblique_b2.max_abs, tb.chain_01.mean, tb.chain_01.max_abs, tb.pair_tc_err_01, worst_closure, diss_m, ke_m, ke_e, h_m, h_e, phi_m, phi_e);
      if (blade) std::printf(" %+.2e (+-%.1e) | %+.2e (+-%.1e) |", w2_m, w2_e, k2_m, k2_e);
      std::printf("\n");
      std::fflush(stdout);
      csv << fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n", name, f, dt, speed,
                         sim_per_hour, -tb.pair_01.mean, tb.pair_01.max_abs, -tb.pair_05.mean, tb.pair_05.max_abs,
                         -tb.wall_01.mean, tb.wall_01.max_abs, tb.floor_03.mean, tb.floor_03.max_abs, tb.oblique_20.mean,
                         tb.oblique_20.max_abs, tb.oblique_b2.mean, tb.oblique_b2.max_abs, tb.chain_01.mean, tb.chain_01.max_abs, tb.pair_tc_err_01, worst_closure, diss_m, ke_m, h_m, phi_m, ke_e, h_e, phi_e, w2_m, w2_e, k2_m, k2_e);
    }
  }
  print_paired(by_start, blade);
  std::printf("(1-e error: the error of 1 - e, i.e. e_ref - e, mean and largest |.| over 16 onset phases; floor, oblique and chain: relative errors\n"
              " against the converged outcome (resolved at dt/16 or dt/32, Verlet at dt/64), over 32 floor phases and 16 onset phases (over b^2: 8 angles, the aggregate of the loss and the worst angle's mean); drifts relative to the dt/4 reference\n"
              " from the same state, mean over the starts with its standard error beside it (one start: the reference's batch-means error);\n"
              " closure relative to the work done by the walls, the worst start's.)\n");
  return 0;
}
