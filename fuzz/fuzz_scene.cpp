// libFuzzer target: a scene file's text through the TOML parser and every check of
// load_scene. A bad scene must end in a SceneError, which `vibrodem` reports with the file,
// the key and the allowed range (exit 2); a crash, a sanitizer report or any other exception
// is a finding.
#include <cstddef>
#include <cstdint>
#include <string>

#include "tools/scene.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    vd::load_scene_text(text, "fuzz-scene.toml");
  } catch (const vd::SceneError&) {
  }
  return 0;
}
