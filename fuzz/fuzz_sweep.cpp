// libFuzzer target: a sweep file's text through load_sweep, which makes and validates every
// point's scene. The file sits in a directory beside the repository's scenes, so the shipped
// bases resolve as they do from sweeps/. A bad sweep must end in a SceneError (which `vibrodem
// sweep` reports with the file, the point and the key, exit 2); a crash, a sanitizer report,
// a hang or any other exception is a finding.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "tools/scene.hpp"
#include "tools/sweep.hpp"

namespace {

// DIR/sweeps/fuzz.toml, with DIR/scenes the repository's scenes
std::string sweep_path() {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("vibrodem-fuzz-sweep-" + std::to_string(::getpid()));
  fs::create_directories(dir / "sweeps");
  if (!fs::exists(dir / "scenes")) fs::create_directory_symlink(VD_SOURCE_DIR "/scenes", dir / "scenes");
  return (dir / "sweeps" / "fuzz.toml").string();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string path = sweep_path();
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  try {
    vd::load_sweep(path);
  } catch (const vd::SceneError&) {
  }
  return 0;
}
