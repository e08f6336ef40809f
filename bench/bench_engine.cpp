// Throughput of the engine on the paper's scenes, and of its parts.
//
// End-to-end: the bed is filled, vibrated for 0.3 s so that it is fluidized (the state the
// paper's statistics come from), then each iteration is one time step; the rate counter
// `grain_steps_per_s` is N steps per second. Run one benchmark at a time on this 2-core
// machine: bench/compare_lammps.sh runs this next to LAMMPS.
#include <benchmark/benchmark.h>

#include <fmt/format.h>

#include <map>
#include <memory>
#include <random>

#include "kernel/contact_history.hpp"
#include "kernel/neighbor_list.hpp"
#include "tools/scene.hpp"
#include "tools/world.hpp"

namespace vd {
namespace {

// the fluidized bed of a paper scene, prepared once per (N, Gamma)
World& fluidized(int n, double gamma) {
  static std::map<std::pair<int, double>, World> cache;
  const auto key = std::make_pair(n, gamma);
  auto it = cache.find(key);
  if (it == cache.end()) {
    const Scene s = load_scene(fmt::format("{}/scenes/paper/blade-free_N{}_G{}.toml", VD_SOURCE_DIR, n, gamma));
    World w = fill(s, nullptr);
    w.engine->run(static_cast<std::uint64_t>(0.3 / s.dt_s));
    it = cache.emplace(key, std::move(w)).first;
  }
  return it->second;
}

void BM_EndToEnd(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const double gamma = state.range(1) / 10.0;
  const int threads = static_cast<int>(state.range(2));
  World& w = fluidized(n, gamma);
  w.engine->set_threads(threads);
  // 100 steps an iteration: one OpenMP region per run() call, as in the runner
  constexpr int kSteps = 100;
  for (auto _ : state) w.engine->run(kSteps);
  state.SetItemsProcessed(state.iterations() * kSteps * n);
  state.counters["grain_steps_per_s"] = benchmark::Counter(static_cast<double>(n) * kSteps * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["candidates_part0"] = static_cast<double>(w.engine->counters().candidates[0]);
  state.counters["candidates_part1"] = static_cast<double>(w.engine->counters().candidates[1]);
  state.counters["gg_contacts_per_grain"] = static_cast<double>(w.engine->counters().pair_contacts_last_step) / n;
  state.SetLabel(fmt::format("N={} Gamma={} threads={}", n, gamma, threads));
}
BENCHMARK(BM_EndToEnd)->ArgsProduct({{300, 1300, 2600}, {195, 398}, {1, 2}})->Unit(benchmark::kMillisecond)->MinTime(2.0)->UseRealTime();

void BM_NeighborBuild(benchmark::State& state) {
  World& w = fluidized(2600, 39.8);
  GrainState g = w.engine->grains();
  NeighborList list;
  for (auto _ : state) list.build(g, 0.5e-3);
  state.counters["ns_per_grain"] = benchmark::Counter(static_cast<double>(g.size()) * state.iterations(), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["candidates_per_grain"] = static_cast<double>(list.size()) / g.size();
}
BENCHMARK(BM_NeighborBuild)->Unit(benchmark::kMicrosecond);

void BM_MortonSort(benchmark::State& state) {
  World& w = fluidized(2600, 39.8);
  GrainState g = w.engine->grains();
  NeighborList list;
  for (auto _ : state) {
    const auto perm = list.morton_permutation(g, 0.5e-3);
    g.permute(perm);
  }
  state.counters["ns_per_grain"] = benchmark::Counter(static_cast<double>(g.size()) * state.iterations(), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_MortonSort)->Unit(benchmark::kMicrosecond);

// touch ~600 live contacts per step (N = 2600 bed at Gamma = 39.8) with 10 % turnover, then sweep
void BM_ContactHistoryStep(benchmark::State& state) {
  ContactHistory h;
  std::mt19937_64 rng(1);
  std::vector<PairKey> live(600);
  for (auto& k : live) k = pair_key(rng() % 2600, rng() % 2600 + 2600);
  std::uint64_t step = 0;
  for (auto _ : state) {
    ++step;
    for (std::size_t i = 0; i < live.size() / 10; ++i) live[rng() % live.size()] = pair_key(rng() % 2600, rng() % 2600 + 2600);
    for (PairKey k : live) benchmark::DoNotOptimize(h.touch(k, step));
    h.sweep(step);
  }
  state.counters["ns_per_contact"] = benchmark::Counter(static_cast<double>(live.size()) * state.iterations(), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_ContactHistoryStep)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace vd

BENCHMARK_MAIN();
