// The streaming observables of one run (docs/physics.md: the observables), built from a plain config: the set
// owns the observers the scene asks for and nothing else, feeds them at every sample, and
// turns them into time series (as they come) and results (at the end).
//
// Output goes through two small sinks, not the H5MD writer itself, so that the set can be
// tested and compared in memory; tools/ connects them to H5mdWriter (/observables/NAME and
// /results/GROUP/NAME).
//
// Time series and their convention. Every series value carries the step and time of the
// sample at which it is known. For the slow components that is the END of their window:
// omega_s at time t is (1/tau) integral_{t-tau}^{t} Omega_c dt', i.e. the paper's Omega_s(t - tau),
// and theta_s at t is the paper's Theta_s(t - tau); before the first window is full (t < tau) they
// are NaN, so that every series of a sample has the same steps. Stamping a value with the step it was
// computed at keeps the file exact across a resume: an H5MD file cut back to the rows with
// step <= the checkpoint's holds exactly what the observers had emitted by then.
//
// Heterogeneity grains: `heterogeneity_grains` points drawn uniformly in the bed's volume
// (the container below the highest grain centre, above the funnel floor; without a container,
// the grains' bounding box) from the scene's seed; each point takes the nearest grain not
// yet taken. The choice is made once, from the first state the set sees, and saved.
//
// Packing fraction (written to the output's metadata too): phi = (sum_i 4/3 pi R_i^3) / V(h),
// with h = 2 <z_i - z_apex> the bed height (twice the mean height of the grain centres above
// the funnel's apex, container frame) and V(h) the container's volume below h, analytic for
// the funnel cylinder of radius R and funnel depth D (floor z_f(r) = D r / R):
//   V(h) = pi R^2 h^3 / (3 D^2)   for h <= D,     V(h) = pi R^2 (h - 2 D / 3)   for h > D,
// capped at the container's height. For a bed of equal spheres packed uniformly from the
// floor to h, the mean centre height is ~h/2 (the funnel shifts it a little), so h estimates
// the bed's top.
//
// Memory does not grow with the run: every observer's state is fixed at construction (the
// msd's levels from the expected duration, the histograms' rings from their longest lag).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "kernel/energy_ledger.hpp"
#include "kernel/engine_snapshot.hpp"
#include "kernel/grains.hpp"
#include "observables/bed_summary.hpp"
#include "observables/crystal_order.hpp"
#include "observables/far_collective.hpp"

namespace vd {

// which observer groups run
struct ObserverGroups {
  bool angles = true;         // GrainAngles; series omega_c, theta_c, omega_s, theta_s
  bool probe = true;          // series probe_omega, probe_theta, probe_omega_s (needs a probe)
  bool msd = true;            // multi-tau msd of theta, Theta_c, Theta_s, theta_i, heterogeneity
  bool spectra = true;        // S(f) of Omega_c and Omega_s
  bool covariance = true;     // C(Theta_c, theta) and <omega^2> - <omega>^2 (needs a probe)
                              // and Omega_far, the grains outside the probe's reach
  bool displacements = true;  // distributions of Theta_c and theta_i displacements
  bool bed = true;            // kinetic energy, mean height, packing fraction
  bool crystal = true;        // crystalline fraction on snapshots
};

struct ObserverConfig {
  ObserverGroups groups;
  bool has_probe = false;
  std::uint64_t sample_every_steps = 100;
  std::uint64_t series_every_samples = 1;  // write every k-th sample's series (the observers see all)
  double dt_s = 1.35e-5;
  double duration_s = 1;      // expected run length: msd's longest lag, spectra's f_min
  std::uint64_t seed = 1;
  int heterogeneity_grains = 100;
  double omega_c_tau_s = 1.35;
  double probe_tau_s = 2.0;
  std::vector<std::uint64_t> displacement_lags_samples = {1, 10, 100, 1000};
  int spectrum_frequencies = 200;
  CrystalOrderParams crystal;
  ProbeReach probe_reach;     // the blade's swept cylinder grown by a grain diameter
  Vec3 gravity_m_s2{0, 0, -9.81};
  // the container, for the packing fraction and the heterogeneity points (radius 0: none)
  double container_radius_m = 0, container_height_m = 0, funnel_depth_m = 0;

  double sample_interval_s() const { return dt_s * static_cast<double>(sample_every_steps); }
  std::uint64_t expected_samples() const;
};

struct ProbeReading {
  double theta_rad = 0, omega_rad_s = 0;
};

// the engine's energy ledger at a sample and the kinetic energy of the boundaries' own
// degrees of freedom (the blade), for the energy budget
struct EnergyReading {
  EnergyLedger ledger;
  double boundary_kinetic_j = 0;
};

// one sample of a series: /observables/NAME
using SeriesSink = std::function<void(const std::string& name, std::uint64_t step, double time_s,
                                      const double* value, std::size_t width, const std::string& unit_si)>;

// one dataset of /results
struct ResultDataset {
  std::string group, name;
  std::vector<double> data;
  std::size_t rows = 0, cols = 1;
  std::string unit_si, description;
};

class ObserverSet {
 public:
  // `first` is the state the run starts from (or resumes at: load() then replaces what was
  // derived from it)
  ObserverSet(const ObserverConfig& config, const GrainState& first);
  ~ObserverSet();
  ObserverSet(const ObserverSet&) = delete;
  ObserverSet& operator=(const ObserverSet&) = delete;

  // one sample at `step` (time t_s); z_offset_m: the container's displacement. Returns the
  // bed's bulk quantities at the sample, which the caller may watch too
  BedSummary sample(const GrainState& grains, std::uint64_t step, double t_s, double z_offset_m,
              const std::optional<ProbeReading>& probe, const SeriesSink& out,
              const std::optional<EnergyReading>& energy = std::nullopt);
  // on snapshots: the crystalline fraction (series crystalline_fraction)
  void snapshot(const GrainState& grains, std::uint64_t step, double t_s, const SeriesSink& out);

  // everything that is not a time series, as it stands now (const: the run may continue)
  std::vector<ResultDataset> results() const;

  std::uint64_t samples() const { return samples_; }
  const ObserverConfig& config() const { return cfg_; }
  const std::vector<std::uint32_t>& heterogeneity_ids() const { return picked_; }
  // the packing fraction's definition, for the output's metadata
  static const char* packing_fraction_definition();

  // exact state, one named part an observer (and "set": the samples and the heterogeneity
  // grains); load() into a set built with the same config checks every part's name and size
  // first (std::invalid_argument)
  std::vector<NamedState> save() const;
  // resume_time_s: the time of the state's last sample, which the run resumes at
  void load(const std::vector<NamedState>& in, double resume_time_s);

 private:
  struct Parts;
  void pick_heterogeneity(const GrainState& g);
  double packing_fraction(const GrainState& g, double mean_height_m) const;

  ObserverConfig cfg_;
  std::unique_ptr<Parts> p_;
  std::vector<std::uint32_t> picked_;  // permanent ids
  std::size_t grains_ = 0;              // the bed's, fixed: the ids a loaded state may name
  std::vector<double> scratch_;
  std::uint64_t samples_ = 0;
};

}  // namespace vd
