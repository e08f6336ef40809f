#include "observables/observer_set.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>

#include <fmt/format.h>

#include "observables/angles.hpp"
#include "observables/bed_summary.hpp"
#include "observables/covariance.hpp"
#include "observables/displacement_histogram.hpp"
#include "observables/flat_state.hpp"
#include "observables/multi_tau.hpp"
#include "observables/slow_component.hpp"
#include "observables/spectrum.hpp"

namespace vd {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}  // namespace

std::uint64_t ObserverConfig::expected_samples() const {
  const auto steps = static_cast<std::uint64_t>(std::llround(duration_s / dt_s));
  return steps / sample_every_steps + 1;
}

struct ObserverSet::Parts {
  std::optional<GrainAngles> angles;
  std::optional<SlowComponent> slow_c, slow_probe;
  std::optional<MultiTauMsd> msd_probe, msd_theta_c, msd_theta_s, msd_theta_i, msd_het;
  std::optional<Covariance> cov, cov_far;
  std::optional<FarCollective> far;
  std::optional<RunningVariance> omega_var;
  std::optional<Spectrum> spec_c, spec_s;
  std::optional<DisplacementHistogram> disp_c, disp_i;
  std::vector<std::uint64_t> lags;  // the displacement lags that fit in the run
};

const char* ObserverSet::packing_fraction_definition() {
  return "phi = (sum of the grains' volumes 4/3 pi R_i^3) / V(h), h = 2 x the mean height of the grain "
         "centres above the funnel's apex (container frame), V(h) = the container's volume below h: "
         "pi R^2 h^3 / (3 D^2) for h <= D (funnel depth D), pi R^2 (h - 2 D / 3) above, h capped at the "
         "container's height";
}

ObserverSet::ObserverSet(const ObserverConfig& config, const GrainState& first)
    : cfg_(config), p_(std::make_unique<Parts>()), grains_(first.size()) {
  const ObserverGroups& g = cfg_.groups;
  const double dt = cfg_.sample_interval_s();
  const std::uint64_t n_samples = cfg_.expected_samples();
  const int n = static_cast<int>(first.size());
  const bool probe = cfg_.has_probe;
  if (g.angles || g.msd || g.spectra || g.covariance || g.displacements) p_->angles.emplace();
  if (g.angles || g.msd || g.spectra) p_->slow_c.emplace(dt, cfg_.omega_c_tau_s);
  if (g.probe && probe) p_->slow_probe.emplace(dt, cfg_.probe_tau_s);
  if (g.msd) {
    MultiTauConfig m;
    m.max_lag_samples = std::max<std::uint64_t>(n_samples, 2);
    m.sample_interval_s = dt;
    if (probe) p_->msd_probe.emplace(m);
    p_->msd_theta_c.emplace(m);
    p_->msd_theta_s.emplace(m);
    m.channels = std::max(n, 1);
    p_->msd_theta_i.emplace(m);
    pick_heterogeneity(first);
    if (!picked_.empty()) {
      m.channels = static_cast<int>(picked_.size());
      m.per_channel = true;
      p_->msd_het.emplace(m);
    }
  }
  if (g.covariance && probe) {
    p_->cov.emplace();
    p_->omega_var.emplace();
    if (cfg_.probe_reach.r_max_m > 0) {
      p_->far.emplace(cfg_.probe_reach);
      p_->cov_far.emplace();
    }
  }
  if (g.spectra) {
    p_->spec_c.emplace(Spectrum::log_spaced(dt, cfg_.duration_s, cfg_.spectrum_frequencies));
    p_->spec_s.emplace(dt, p_->spec_c->frequencies_hz());
  }
  if (g.displacements) {
    for (std::uint64_t lag : cfg_.displacement_lags_samples)
      if (lag >= 1 && lag < n_samples) p_->lags.push_back(lag);
    if (!p_->lags.empty()) {
      DisplacementHistogramConfig d;
      d.lags_samples = p_->lags;
      p_->disp_c.emplace(d);
      d.channels = std::max(n, 1);
      p_->disp_i.emplace(d);
    }
  }
}

ObserverSet::~ObserverSet() = default;

void ObserverSet::pick_heterogeneity(const GrainState& g) {
  const std::size_t n = g.size();
  const std::size_t k = std::min<std::size_t>(static_cast<std::size_t>(std::max(cfg_.heterogeneity_grains, 0)), n);
  picked_.clear();
  if (k == 0) return;
  // the bed's volume: below the highest grain centre, above the funnel floor, inside the side
  // wall; without a container, the grains' bounding box
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (std::size_t i = 0; i < n; ++i) {
    const double p[3] = {g.x[i], g.y[i], g.z[i]};
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], p[a]), hi[a] = std::max(hi[a], p[a]);
  }
  std::mt19937_64 rng(cfg_.seed * 0x9E3779B97F4A7C15ull + 0x68657465ull);  // "hete"
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<char> taken(n, 0);
  const double radius = cfg_.container_radius_m, depth = cfg_.funnel_depth_m;
  while (picked_.size() < k) {
    double p[3];
    if (radius > 0) {
      const double r = radius * std::sqrt(u(rng)), phi = 2 * M_PI * u(rng), z = hi[2] * u(rng);
      if (z < depth * r / radius) continue;  // below the funnel floor
      p[0] = r * std::cos(phi), p[1] = r * std::sin(phi), p[2] = z;
    } else {
      for (int a = 0; a < 3; ++a) p[a] = lo[a] + (hi[a] - lo[a]) * u(rng);
    }
    std::size_t best = n;
    double best_d2 = INFINITY;
    for (std::size_t i = 0; i < n; ++i) {
      if (taken[i]) continue;
      const double dx = g.x[i] - p[0], dy = g.y[i] - p[1], dz = g.z[i] - p[2];
      const double d2 = dx * dx + dy * dy + dz * dz;
      if (d2 < best_d2) best_d2 = d2, best = i;
    }
    taken[best] = 1;
    picked_.push_back(g.id[best]);
  }
}

double ObserverSet::packing_fraction(const GrainState& g, double mean_height_m) const {
  const double r_c = cfg_.container_radius_m, d = cfg_.funnel_depth_m;
  const double h = std::min(2 * mean_height_m, cfg_.container_height_m);
  if (!(h > 0)) return 0;
  const double v = (h <= d) ? M_PI * r_c * r_c * h * h * h / (3 * d * d) : M_PI * r_c * r_c * (h - 2 * d / 3);
  double grains = 0;
  for (std::size_t i = 0; i < g.size(); ++i) grains += 4.0 / 3.0 * M_PI * std::pow(g.radius_m[i], 3);
  return grains / v;
}

BedSummary ObserverSet::sample(const GrainState& grains, std::uint64_t step, double t_s, double z_offset_m,
                         const std::optional<ProbeReading>& probe, const SeriesSink& sink,
                         const std::optional<EnergyReading>& energy) {
  Parts& p = *p_;
  const bool write = samples_ % std::max<std::uint64_t>(cfg_.series_every_samples, 1) == 0;
  const auto out = [&](const std::string& name, std::uint64_t st, double t, const double* v, std::size_t w,
                       const std::string& unit) {
    if (write) sink(name, st, t, v, w, unit);
  };
  const ObserverGroups& g = cfg_.groups;
  if (p.angles) {
    p.angles->sample(grains, t_s);
    const double omega_c = p.angles->omega_c(), theta_c = p.angles->theta_c();
    const std::vector<double>& theta_i = p.angles->theta_by_id();
    if (g.angles) {
      out("omega_c", step, t_s, &omega_c, 1, "rad s-1");
      out("theta_c", step, t_s, &theta_c, 1, "rad");
    }
    if (p.slow_c) {
      const auto s = p.slow_c->add(omega_c);
      if (g.angles) {  // NaN until the first window is full: the same steps as omega_c
        out("omega_s", step, t_s, s ? &s->omega_s : &kNaN, 1, "rad s-1");
        out("theta_s", step, t_s, s ? &s->theta_s : &kNaN, 1, "rad");
      }
      if (s && p.msd_theta_s) p.msd_theta_s->add(s->theta_s);
      if (s && p.spec_s) p.spec_s->add(s->omega_s);
    }
    if (p.msd_theta_c) p.msd_theta_c->add(theta_c);
    if (p.msd_theta_i) p.msd_theta_i->add(theta_i.data());
    if (p.msd_het) {
      scratch_.resize(picked_.size());
      for (std::size_t c = 0; c < picked_.size(); ++c) scratch_[c] = theta_i[picked_[c]];
      p.msd_het->add(scratch_.data());
    }
    if (p.spec_c) p.spec_c->add(omega_c);
    if (p.disp_c) p.disp_c->add(theta_c);
    if (p.disp_i) p.disp_i->add(theta_i.data());
    if (p.cov && probe) p.cov->add(theta_c, probe->theta_rad);
    if (p.far && probe) {
      p.far->sample(grains, p.angles->thetadot_by_id(), t_s);
      const double omega_far = p.far->omega_far(), theta_far = p.far->theta_far(), in_reach = p.far->grains_in_reach();
      out("omega_c_far", step, t_s, &omega_far, 1, "rad s-1");
      out("theta_c_far", step, t_s, &theta_far, 1, "rad");
      out("grains_in_probe_reach", step, t_s, &in_reach, 1, "1");
      p.cov_far->add(theta_far, probe->theta_rad);
    }
  }
  if (probe) {
    if (g.probe) {
      out("probe_omega", step, t_s, &probe->omega_rad_s, 1, "rad s-1");
      out("probe_theta", step, t_s, &probe->theta_rad, 1, "rad");
    }
    if (p.slow_probe) {
      const auto s = p.slow_probe->add(probe->omega_rad_s);
      out("probe_omega_s", step, t_s, s ? &s->omega_s : &kNaN, 1, "rad s-1");
    }
    if (p.msd_probe) p.msd_probe->add(probe->theta_rad);
    if (p.omega_var) p.omega_var->add(probe->omega_rad_s);
  }
  const BedSummary b = summarize(grains, cfg_.gravity_m_s2, z_offset_m);
  if (g.bed) {
    const double n = static_cast<double>(std::max<std::size_t>(grains.size(), 1));
    const double ke[2] = {b.kinetic_translational_j / n, b.kinetic_rotational_j / n};
    out("kinetic_energy", step, t_s, ke, 2, "J");
    out("mean_height", step, t_s, &b.mean_height_m, 1, "m");
    if (cfg_.container_radius_m > 0) {
      const double phi = packing_fraction(grains, b.mean_height_m);
      out("packing_fraction", step, t_s, &phi, 1, "1");
    }
    if (energy) {  // the energy budget (EnergyLedger): everything cumulative from the run's start
      const EnergyLedger& l = energy->ledger;
      const double kinetic = energy->boundary_kinetic_j + b.kinetic_translational_j + b.kinetic_rotational_j;
      const double budget[5] = {l.wall_work_j, l.contact_work_j, l.elastic_j, kinetic, b.potential_j};
      out("energy_budget", step, t_s, budget, 5, "J");
    }
  }
  ++samples_;
  return b;
}

void ObserverSet::snapshot(const GrainState& grains, std::uint64_t step, double t_s, const SeriesSink& out) {
  if (!cfg_.groups.crystal) return;
  const double f = crystal_order(grains, cfg_.crystal).crystalline_fraction;
  out("crystalline_fraction", step, t_s, &f, 1, "1");
}

std::vector<ResultDataset> ObserverSet::results() const {
  const Parts& p = *p_;
  std::vector<ResultDataset> r;
  const auto add = [&](std::string group, std::string name, std::vector<double> data, std::size_t cols,
                       std::string unit, std::string what) {
    if (data.empty()) return;
    const std::size_t rows = data.size() / cols;
    r.push_back({std::move(group), std::move(name), std::move(data), rows, cols, std::move(unit), std::move(what)});
  };
  const auto msd = [&](const std::optional<MultiTauMsd>& m, const std::string& name, const std::string& what) {
    if (!m) return;
    const MsdResult res = m->result();
    const std::string group = "msd/" + name;
    add(group, "lag_s", res.lag_s, 1, "s", "lag T of " + what);
    add(group, "msd", res.msd, 1, "rad2", "<(x(t+T) - x(t))^2> of " + what + " (multiple-tau, Ramirez et al. 2010)");
    add(group, "pairs", res.pairs, 1, "1", "pairs averaged at each lag");
    if (m->config().per_channel)
      add(group, "msd_per_grain", res.msd_per_channel, static_cast<std::size_t>(m->config().channels), "rad2",
          "msd of each grain (columns: grain_id's order), rows: lags");
  };
  msd(p.msd_probe, "theta", "the probe's angle theta");
  msd(p.msd_theta_c, "theta_c", "Theta_c");
  msd(p.msd_theta_s, "theta_s", "Theta_s (the slow component, tau = omega_c_tau_s)");
  msd(p.msd_theta_i, "theta_i", "the grains' theta_i, averaged over grains");
  if (p.msd_het) {
    msd(p.msd_het, "heterogeneity", "theta_i of grains picked uniformly in space");
    std::vector<double> ids(picked_.begin(), picked_.end());
    add("msd/heterogeneity", "grain_id", ids, 1, "1",
        "permanent ids (rows of /state/id) of the grains, nearest each to one of points drawn uniformly in the bed's "
        "volume from the scene's seed");
  }
  const auto spectrum = [&](const std::optional<Spectrum>& s, const std::string& name, const std::string& what) {
    if (!s || s->samples() == 0) return;
    add("spectrum/" + name, "frequency_hz", s->frequencies_hz(), 1, "Hz", "frequencies f, log-spaced");
    add("spectrum/" + name, "power", s->power(), 1, "rad2 s-1",
        "S(f) = |integral " + what + " e^{i 2 pi f t} dt|^2 / (2 pi t_TOT)");
  };
  spectrum(p.spec_c, "omega_c", "Omega_c");
  spectrum(p.spec_s, "omega_s", "Omega_s");
  const auto displacements = [&](const std::optional<DisplacementHistogram>& h, const std::string& name) {
    if (!h) return;
    for (std::size_t l = 0; l < h->lags(); ++l) {
      const DisplacementDistribution d = h->result(l);
      if (d.count < 2 || !(d.std > 0)) continue;
      const std::string group = "displacements/" + name + "_lag" + std::to_string(p.lags[l]);
      add(group, "u", d.u, 1, "1", "bin centre of (x(t+T) - x(t) - mean) / std");
      add(group, "density", d.density, 1, "1", "probability density of u");
      add(group, "moments", {d.lag_samples, d.lag_samples * cfg_.sample_interval_s(), d.count, d.mean, d.std, d.skewness, d.kurtosis},
          1, "", "lag_samples, lag_s, count, mean (rad), std (rad), skewness, kurtosis (3: Gaussian)");
    }
  };
  displacements(p.disp_c, "theta_c");
  displacements(p.disp_i, "theta_i");
  if (p.cov) {
    add("covariance", "C_thetac_theta", {p.cov->coefficient()}, 1, "1",
        "C(Theta_c, theta) = 1 - <(x' - y')^2> / (<x'^2> + <y'^2>), x' = x - <x>, over the whole run");
    add("covariance", "omega_variance", {p.omega_var->variance()}, 1, "rad2 s-2", "<omega^2> - <omega>^2 of the probe");
    add("covariance", "omega_mean", {p.omega_var->mean()}, 1, "rad s-1", "<omega> of the probe");
    if (p.cov_far)
      add("covariance", "C_thetafar_theta", {p.cov_far->coefficient()}, 1, "1",
          "C(Theta_far, theta): as C_thetac_theta with Theta_far, the collective angle of the grains outside the "
          "probe's reach (its swept cylinder grown by one grain diameter)");
  }
  if (cfg_.groups.bed && cfg_.container_radius_m > 0)
    add("definitions", "packing_fraction", {2.0}, 1, "1", packing_fraction_definition());
  if (p.slow_c || p.slow_probe)
    add("definitions", "slow_components", {p.slow_c ? p.slow_c->tau_s() : 0.0, p.slow_probe ? p.slow_probe->tau_s() : 0.0}, 1, "s",
        "tau of Omega_s and of the probe's omega_s; the series omega_s, theta_s and probe_omega_s at time t hold the "
        "window [t - tau, t] (the paper's Omega_s(t - tau), Theta_s(t - tau)), NaN for t < tau");
  return r;
}

namespace {
// every observer present, under its name in a checkpoint, in a fixed order
template <class Parts, class Visit>
void for_each_observer(Parts& p, Visit&& visit) {
  if (p.angles) visit("angles", *p.angles);
  if (p.slow_c) visit("slow_omega_c", *p.slow_c);
  if (p.slow_probe) visit("slow_probe_omega", *p.slow_probe);
  if (p.msd_probe) visit("msd_theta", *p.msd_probe);
  if (p.msd_theta_c) visit("msd_theta_c", *p.msd_theta_c);
  if (p.msd_theta_s) visit("msd_theta_s", *p.msd_theta_s);
  if (p.msd_theta_i) visit("msd_theta_i", *p.msd_theta_i);
  if (p.msd_het) visit("msd_heterogeneity", *p.msd_het);
  if (p.cov) visit("covariance", *p.cov), visit("omega_variance", *p.omega_var);
  if (p.far) visit("far_from_probe", *p.far), visit("covariance_far", *p.cov_far);
  if (p.spec_c) visit("spectrum_omega_c", *p.spec_c);
  if (p.spec_s) visit("spectrum_omega_s", *p.spec_s);
  if (p.disp_c) visit("displacements_theta_c", *p.disp_c);
  if (p.disp_i) visit("displacements_theta_i", *p.disp_i);
}
}  // namespace

std::vector<NamedState> ObserverSet::save() const {
  std::vector<NamedState> out{{"set", {static_cast<double>(samples_)}}};
  for (std::uint32_t id : picked_) out[0].values.push_back(id);
  for_each_observer(*p_, [&](const char* name, const auto& o) {
    out.push_back({name, {}});
    o.save(out.back().values);
  });
  return out;
}

void ObserverSet::load(const std::vector<NamedState>& in, double resume_time_s) {
  const auto fail = [](const std::string& what) {
    throw std::invalid_argument("checkpoint: the observers' state does not fit this scene's observers (" + what + ")");
  };
  // every part in this set's order, each read within its bounds and to its end
  std::vector<std::string> mine{"set"};
  for_each_observer(*p_, [&](const char* name, const auto&) { mine.push_back(name); });
  if (in.size() != mine.size()) fail(std::to_string(in.size()) + " parts, this scene's have " + std::to_string(mine.size()));
  for (std::size_t k = 0; k < in.size(); ++k)
    if (in[k].name != mine[k])
      fail("part " + std::to_string(k) + " is '" + in[k].name + "', this scene's is '" + mine[k] + "'");
  const auto read = [&](std::size_t k, const auto& load) {
    flat::Cursor c(in[k].values);
    try {
      load(c);
    } catch (const std::invalid_argument& e) {
      fail("part " + in[k].name + ": " + e.what());
    }
    if (!c.at_end()) fail("part " + in[k].name + " holds more numbers than it reads");
  };
  read(0, [&](flat::Cursor& c) {
    samples_ = flat::next_count(c, "observers");
    for (std::uint32_t& id : picked_) {
      const std::uint64_t v = flat::next_count(c, "observers");
      if (v >= grains_) throw std::invalid_argument("a heterogeneity grain's id " + std::to_string(v) + " is not one of the bed's");
      id = static_cast<std::uint32_t>(v);
    }
  });
  std::size_t k = 1;
  for_each_observer(*p_, [&](const char*, auto& o) { read(k++, [&](flat::Cursor& c) { o.load(c); }); });
  // the parts agree with each other and with the run they resume: every sample seen by the
  // observers that count them, the last one at the resume time, over the bed's grains
  const auto agree = [&](const char* name, std::uint64_t samples, double time_s) {
    if (samples != samples_)
      fail(fmt::format("part {} has seen {} samples, part set {}", name, samples, samples_));
    if (samples_ > 0 && time_s != resume_time_s)
      fail(fmt::format("part {}'s last sample is at t = {} s, the run resumes at {} s", name, time_s, resume_time_s));
  };
  if (p_->angles) {
    agree("angles", p_->angles->samples(), p_->angles->time_s());
    if (samples_ > 0 && p_->angles->grains() != grains_)
      fail(fmt::format("part angles holds {} grains, the bed has {}", p_->angles->grains(), grains_));
  }
  if (p_->far) agree("far_from_probe", p_->far->samples(), p_->far->time_s());
}

}  // namespace vd
