// libFuzzer target: an initial_csv file (the input) read into the paper's blade-free scene,
// through every check of the grains it lists (columns, numbers, overlaps, inside the
// container). A bad file must end in a SceneError naming the file, the line and the column;
// anything else is a finding.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <unistd.h>

#include "tools/scene.hpp"
#include "tools/world.hpp"

namespace {

// the shipped blade-free paper scene, its grains from the CSV instead of a pour
std::string csv_scene() {
  std::ifstream in(VD_SOURCE_DIR "/scenes/paper/blade-free_N2600_G39.8.toml");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string count = "count = 2600";
  const auto at = text.find(count);
  if (at == std::string::npos) std::abort();  // the shipped scene changed: this target must follow it
  return text.replace(at, count.size(), "initial_csv = \"fuzz-grains.csv\"");
}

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
    static const std::string scene = csv_scene();
    const vd::Scene s = vd::load_scene_text(scene, (dir / "scene.toml").string());
    vd::explicit_grains(s, vd::read_initial_grains(s));
  } catch (const vd::SceneError&) {
  }
  return 0;
}
