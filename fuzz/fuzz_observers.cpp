// libFuzzer target: ObserverSet::load on the observers' state of a checkpoint, altered by the
// input. The input is a list of (index, value) pairs, each overwriting one number of a valid
// state (the parts laid end to end) or, past the end, resizing one part (a checkpoint's CRC
// can be forged; its contents must still be checked). load must refuse what is not a state of
// these observers with std::invalid_argument; what it accepts must go on sampling and give
// its results without a crash or a sanitizer's report.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <vector>

#include "fuzz/part_edits.hpp"
#include "observables/observer_set.hpp"
#include "tools/runner.hpp"
#include "tools/scene.hpp"

namespace {

// the paper's blade scene, shortened so the observers' state stays small (a few thousand
// numbers), with 40 grains in the container
struct Bed {
  vd::ObserverConfig config;
  vd::GrainState grains;
};

Bed make_bed() {
  vd::Scene s = vd::load_scene(VD_SOURCE_DIR "/scenes/paper-blade/blade_N300_G39.8.toml");
  s.duration_s = 0.2;
  s.observers.heterogeneity_grains = 5;
  Bed b{vd::observer_config(s), {}};
  const double r = s.grains.diameter_m / 2;
  for (int i = 0; i < 40; ++i) {
    const double a = 0.7 * i, rho = 0.005 + 0.0009 * i;
    b.grains.add(rho * std::cos(a), rho * std::sin(a), 0.02 + 0.0005 * i, r, 2.6e-4, 0);
  }
  return b;
}

// moves the bed a little, the same way every time, and samples it
void advance(vd::ObserverSet& set, vd::GrainState& g, std::uint64_t& step, int samples) {
  const auto ignore = [](const std::string&, std::uint64_t, double, const double*, std::size_t, const std::string&) {};
  for (int k = 0; k < samples; ++k) {
    for (std::size_t i = 0; i < g.size(); ++i) {
      const double c = std::cos(1e-3 * (1 + i % 3)), s = std::sin(1e-3 * (1 + i % 3));
      const double x = g.x[i], y = g.y[i];
      g.x[i] = c * x - s * y;
      g.y[i] = s * x + c * y;
      g.vx[i] = -y;
      g.vy[i] = x;
    }
    step += set.config().sample_every_steps;
    const double t = static_cast<double>(step) * set.config().dt_s;
    set.sample(g, step, t, 0.0, vd::ProbeReading{0.01 * static_cast<double>(k), 0.1}, ignore);
    if (k % 20 == 0) set.snapshot(g, step, t, ignore);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const Bed bed = make_bed();
  static const std::vector<vd::NamedState> valid = [] {
    vd::GrainState g = bed.grains;
    vd::ObserverSet set(bed.config, g);
    std::uint64_t step = 0;
    advance(set, g, step, 60);
    return set.save();
  }();
  static const double valid_time_s = 60.0 * static_cast<double>(bed.config.sample_every_steps) * bed.config.dt_s;
  std::vector<vd::NamedState> state = valid;
  std::vector<std::vector<double>*> parts;
  for (vd::NamedState& p : state) parts.push_back(&p.values);
  apply_part_edits<std::uint32_t>(data, size, parts);
  vd::GrainState g = bed.grains;
  vd::ObserverSet set(bed.config, g);
  try {
    set.load(state, valid_time_s);
  } catch (const std::invalid_argument&) {
    return 0;
  }
  std::uint64_t step = 60 * bed.config.sample_every_steps;
  advance(set, g, step, 30);
  (void)set.results();
  return 0;
}
