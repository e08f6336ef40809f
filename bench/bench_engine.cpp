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
#include <tuple>

#include "geometry/walls.hpp"
#include "kernel/contact_history.hpp"
#include "kernel/contact_kernel.hpp"
#include "kernel/neighbor_list.hpp"
#include "tools/scene.hpp"
#include "tools/world.hpp"

namespace vd {
namespace {

// the fluidized bed of a paper scene (blade-free, or with the blade), prepared once per (N,
// Gamma, collision scheme, time step as a multiple of the scene's): filled and vibrated for
// 0.3 s at the scene's step, then continued at the asked one
World& fluidized(int n, double gamma, Collision scheme = Collision::verlet, int dt_factor = 1, bool blade = false) {
  static std::map<std::tuple<int, double, Collision, int, bool>, World> cache;
  const auto key = std::make_tuple(n, gamma, scheme, dt_factor, blade);
  auto it = cache.find(key);
  if (it == cache.end()) {
    Scene s = load_scene(blade ? fmt::format("{}/scenes/paper-blade/blade_N{}_G{}.toml", VD_SOURCE_DIR, n, gamma)
                               : fmt::format("{}/scenes/paper/blade-free_N{}_G{}.toml", VD_SOURCE_DIR, n, gamma));
    s.collision = scheme;
    World w = fill(s, nullptr);
    w.engine->run(static_cast<std::uint64_t>(0.3 / s.dt_s));
    if (dt_factor != 1) {
      const double t_s = w.engine->time_s();
      World at_step = make_world(s.with_time_step(dt_factor * s.dt_s), w.engine->grains(), t_s);
      if (w.blade) at_step.blade->set_state(w.blade->theta(), w.blade->omega());  // the grains sit around it
      w = std::move(at_step);
    }
    it = cache.emplace(key, std::move(w)).first;
  }
  return it->second;
}

void BM_EndToEnd(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const double gamma = state.range(1) / 10.0;
  const int threads = static_cast<int>(state.range(2));
  const Collision scheme = state.range(3) == 1 ? Collision::resolved : Collision::verlet;
  const int dt_factor = static_cast<int>(state.range(4));
  const bool blade = state.range(5) == 1;
  World& w = fluidized(n, gamma, scheme, dt_factor, blade);
  w.engine->set_threads(threads);
  // 100 steps an iteration: one OpenMP region per run() call, as in the runner
  constexpr int kSteps = 100;
  const auto tests = [&] { return w.engine->candidate_tests(); };
  const std::uint64_t tests_before = tests(), builds_before = w.engine->counters().list_builds;
  const std::uint64_t refreshes_before = w.engine->counters().near_refreshes;
  for (auto _ : state) w.engine->run(kSteps);
  const double ksteps = kSteps * state.iterations() / 1000.0;
  state.counters["builds_per_kstep"] = static_cast<double>(w.engine->counters().list_builds - builds_before) / ksteps;
  state.counters["near_lists_per_kstep"] = static_cast<double>(w.engine->counters().near_refreshes - refreshes_before) / ksteps;
  state.counters["listed_per_grain"] = static_cast<double>(w.engine->counters().pairs_listed_last_step) / n;
  state.counters["tests_per_grain_step"] = static_cast<double>(tests() - tests_before) / (static_cast<double>(n) * kSteps * state.iterations());
  state.SetItemsProcessed(state.iterations() * kSteps * n);
  state.counters["grain_steps_per_s"] = benchmark::Counter(static_cast<double>(n) * kSteps * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["candidates_part0"] = static_cast<double>(w.engine->counters().candidates[0]);
  state.counters["candidates_part1"] = static_cast<double>(w.engine->counters().candidates[1]);
  state.counters["gg_contacts_per_grain"] = static_cast<double>(w.engine->counters().pair_contacts_last_step) / n;
  // the paper's simulated time an hour of this would run
  state.counters["sim_s_per_hour"] = benchmark::Counter(kSteps * state.iterations() * w.engine->settings().dt_s * 3600,
                                                        benchmark::Counter::kIsRate);
  state.SetLabel(fmt::format("N={} Gamma={} threads={} {} dt={}x{}", n, gamma, threads,
                             scheme == Collision::resolved ? "resolved" : "verlet", dt_factor, blade ? " blade" : ""));
}
// arguments: N, 10 Gamma, threads, scheme (0 verlet, 1 resolved), dt / the scene's, blade (0
// the blade-free scene, 1 the blade's); with the blade, each cell at the step the README's
// table gives it (the paper's production runs)
BENCHMARK(BM_EndToEnd)
    ->ArgsProduct({{300, 1300, 2600}, {195, 398}, {1, 2}, {0}, {1}, {0}})
    ->ArgsProduct({{300, 1300, 2600}, {398}, {1, 2}, {1}, {1, 2, 3}, {0}})
    ->ArgsProduct({{1300}, {195, 398}, {1, 2}, {1}, {3}, {1}})
    ->ArgsProduct({{1600}, {195}, {1, 2}, {1}, {2}, {1}})
    ->ArgsProduct({{1600}, {398}, {1, 2}, {1}, {3}, {1}})
    ->ArgsProduct({{2600}, {195, 398}, {1, 2}, {0}, {1}, {1}})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0)
    ->UseRealTime();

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
    const auto perm = list.morton_permutation(g, 0.5e-3, 20);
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

// The contact law alone over the touching pairs of the fluidized N = 2600 bed, repeated to
// 4096 contacts: scalar reference against xsimd, both collision schemes. Per contact, Verlet:
// ~150 flops (counted from the law: 3 sqrt, 2 div, ~60 mul, ~70 add/sub/fma), 31 gathered
// doubles, 3 scattered; resolved adds the sub-stepped normal force: four flows of 4
// sub-steps (each ~18 flops and 1 sqrt) with a force evaluation to start each (1 sqrt, ~7
// flops), 2 more force evaluations, the rate fit (4 div, ~25 flops): ~400 flops more.
void BM_ContactKernel(benchmark::State& state) {
  const bool simd = state.range(0) == 1;
  const Collision scheme = state.range(1) == 1 ? Collision::resolved : Collision::verlet;
  const double flops = scheme == Collision::resolved ? 550.0 : 150.0;
  World& w = fluidized(2600, 39.8);
  const GrainState& g = w.engine->grains();
  // touching pairs of the bed, found by brute force over a cell-free O(N^2) scan
  ContactList list;
  std::vector<std::array<std::int64_t, 2>> pairs;
  for (std::size_t i = 0; i < g.size() && pairs.size() < 4096; ++i)
    for (std::size_t j = i + 1; j < g.size(); ++j) {
      const double dx = g.x[i] - g.x[j], dy = g.y[i] - g.y[j], dz = g.z[i] - g.z[j], rs = g.radius_m[i] + g.radius_m[j];
      if (dx * dx + dy * dy + dz * dz < rs * rs) pairs.push_back({static_cast<std::int64_t>(i), static_cast<std::int64_t>(j)});
    }
  const std::size_t n = 4096;
  list.reserve(n + simd_width(scheme));
  for (std::size_t q = 0; q < n; ++q) {
    list.i[q] = pairs[q % pairs.size()][0];
    list.j[q] = pairs[q % pairs.size()][1];
    list.k[q] = static_cast<std::int64_t>(q);
    list.m[q] = 0;
  }
  list.count = n;
  list.pad(simd ? simd_width(scheme) : 1);
  ShearArrays shear;
  shear.assign(n);
  CoefficientArrays c;
  c.materials = 1;
  c.kn = {153e6}; c.kt = {355e6}; c.gamma_n = {3e4}; c.gamma_t = {1e4}; c.mu = {0.5};
  for (auto _ : state) {
    if (simd) contact_forces_simd(g, c, 1.35e-5, list, shear, scheme);
    else contact_forces_scalar(g, c, 1.35e-5, list, shear, scheme);
    benchmark::DoNotOptimize(list.fx.data());
  }
  state.counters["ns_per_contact"] = benchmark::Counter(static_cast<double>(n) * state.iterations(), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["GFLOP_per_s"] = benchmark::Counter(flops * n * state.iterations() / 1e9, benchmark::Counter::kIsRate);
  state.SetLabel(fmt::format("{}, {}", simd ? fmt::format("xsimd, {} lanes", simd_width(scheme)) : "scalar reference",
                             scheme == Collision::resolved ? "resolved" : "verlet"));
}
BENCHMARK(BM_ContactKernel)->ArgsProduct({{0, 1}, {0, 1}})->Unit(benchmark::kMicrosecond);

// the walls of the funnel container against the fluidized bed: candidate lists rebuilt once,
// then the per-step contact evaluation
void BM_WallContacts(benchmark::State& state) {
  World& w = fluidized(2600, 39.8);
  const GrainState& g = w.engine->grains();
  Walls walls(w.walls->shapes(), w.walls->motion(), {ContactCoefficients{61.1e6, 132e6, 3e7, 1e5, 0.5}});
  walls.save_histories(g);
  const SlotRanges all{{0, g.size()}};
  walls.rebuild(g, w.engine->time_s(), 0.5e-3, 0, all);
  GrainState copy = g;
  const ForceView f{copy.fx.data(), copy.fy.data(), copy.fz.data(), copy.tx.data(), copy.ty.data(), copy.tz.data(),
                    copy.excess_fx.data(), copy.excess_fy.data(), copy.excess_fz.data()};
  for (auto _ : state) walls.add_forces(copy, f, w.engine->time_s(), vd::ContactStep{1.35e-5}, 0);
  state.counters["ns_per_grain"] = benchmark::Counter(static_cast<double>(g.size()) * state.iterations(), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["wall_contacts"] = static_cast<double>(walls.contacts_last_step());
}
BENCHMARK(BM_WallContacts)->Unit(benchmark::kMicrosecond);

// the neighbour build over bed densities: the same grains in a box of side scaled so that
// the packing is the given fraction (per mille), N = 300 .. 2600
void BM_NeighborBuildDensity(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const double phi = state.range(1) / 1000.0;
  const double side = std::cbrt(n * (M_PI / 6) * std::pow(0.004, 3) / phi);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0, side);
  GrainState g;
  for (int i = 0; i < n; ++i) g.add(u(rng), u(rng), u(rng), 0.002, 2.7e-4, 0);
  NeighborList list;
  for (auto _ : state) list.build(g, 0.5e-3);
  state.counters["ns_per_grain"] = benchmark::Counter(static_cast<double>(n) * state.iterations(), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["candidates_per_grain"] = static_cast<double>(list.size()) / n;
}
BENCHMARK(BM_NeighborBuildDensity)->ArgsProduct({{300, 1300, 2600}, {50, 200, 400}})->Unit(benchmark::kMicrosecond);

// Grains at rest on a cubic lattice, no gravity, no walls: a step is the integrator plus the
// candidate test alone. Spacing 10 mm: no candidates (the integrator's cost); 4.3 mm: each
// grain has its 3 half-list lattice neighbours as candidates, none touching.
void BM_IntegratorAndCandidates(benchmark::State& state) {
  const double spacing = state.range(0) / 10.0 * 1e-3;
  const int side = 14;  // 2744 grains
  GrainState g;
  for (int a = 0; a < side; ++a)
    for (int b = 0; b < side; ++b)
      for (int c = 0; c < side; ++c) g.add(a * spacing, b * spacing, c * spacing, 0.002, 2.7e-4, 0);
  EngineSettings settings;
  settings.gravity_m_s2 = {0, 0, 0};
  settings.threads = static_cast<int>(state.range(1));
  CoefficientTable table(1);
  table.set(0, 0, ContactCoefficients{153e6, 355e6, 3e4, 1e4, 0.5});
  Engine e(std::move(g), table, settings);
  e.run(1);
  constexpr int kSteps = 100;
  for (auto _ : state) e.run(kSteps);
  const double n = static_cast<double>(e.grains().size());
  state.counters["ns_per_grain_step"] = benchmark::Counter(n * kSteps * state.iterations(), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["candidates_per_grain"] = static_cast<double>(e.counters().candidates[0] + e.counters().candidates[1]) / n;
}
BENCHMARK(BM_IntegratorAndCandidates)->ArgsProduct({{100, 43}, {1, 2}})->Unit(benchmark::kMicrosecond)->UseRealTime();

}  // namespace
}  // namespace vd

BENCHMARK_MAIN();
