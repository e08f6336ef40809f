// libFuzzer target: an initial_csv file (the input) read into a scene of the paper's steel
// grains in its container, through every check of the grains it lists (columns, numbers,
// overlaps, inside the container). A bad file must end in a SceneError naming the file, the
// line and the column; anything else is a finding.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "tools/scene.hpp"
#include "tools/world.hpp"

namespace {

const std::string kScene = R"([scene]
name = "fuzz_csv"
[container]
radius_m = 0.045
height_m = 0.047
funnel_depth_m = 0.0127
material = "plexiglas"
[grains]
diameter_m = 0.004
density_kg_m3 = 8057.2
material = "steel"
initial_csv = "fuzz-grains.csv"
[materials.steel]
youngs_modulus_pa = 210e6
poisson_ratio = 0.293
[materials.plexiglas]
youngs_modulus_pa = 33e6
poisson_ratio = 0.370
[[contact]]
between = ["steel", "steel"]
kn_pa = 153e6
kt_pa = 355e6
gamma_n_per_s_m = 3e4
gamma_t_per_s_m = 1e4
mu = 0.5
[[contact]]
between = ["steel", "plexiglas"]
kn_pa = 61.1e6
kt_pa = 132e6
gamma_n_per_s_m = 3e7
gamma_t_per_s_m = 1e5
mu = 0.5
[time]
dt_s = 1.35e-5
duration_s = 0.01
)";

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::filesystem::path dir = [] {
    auto d = std::filesystem::temp_directory_path() / ("vibrodem-fuzz-csv-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  {
    std::ofstream csv(dir / "fuzz-grains.csv", std::ios::binary | std::ios::trunc);
    csv.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  try {
    const vd::Scene s = vd::load_scene_text(kScene, (dir / "scene.toml").string());
    vd::explicit_grains(s);
  } catch (const vd::SceneError&) {
  }
  return 0;
}
