// libFuzzer target: Engine::restore on a snapshot altered by the input. The input is a list
// of (index, value) pairs, each overwriting one number of a valid snapshot of three grains
// in the paper's container with its blade, its parts laid end to end (grains, contacts'
// shears and ids, each boundary's block), or resizing a part (a checkpoint's CRC can be
// forged; its contents must still be checked). restore must refuse what is not a state of this engine with
// std::invalid_argument; what it accepts must step without a crash, or stop with the
// stability guard's StabilityError.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "fuzz/part_edits.hpp"
#include "kernel/engine.hpp"
#include "tools/scene.hpp"
#include "tools/world.hpp"

namespace {

vd::World three_grains() {
  const vd::Scene s = vd::load_scene(VD_SOURCE_DIR "/scenes/paper-blade/blade_N300_G39.8.toml");
  vd::GrainState g;
  const double r = s.grains.diameter_m / 2, m = s.grains.density_kg_m3 * 4.0 / 3.0 * 3.14159265358979 * r * r * r;
  const int steel = s.material_id(s.grains.material);
  g.add(0.030, 0.0, 0.025, r, m, steel);
  g.add(-0.030, 0.0, 0.025, r, m, steel);
  g.add(0.0, 0.035, 0.030, r, m, steel);
  return vd::make_world(s, std::move(g), 0.0);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const vd::EngineSnapshot valid = [] {
    vd::World w = three_grains();
    w.engine->run(10);
    return w.engine->snapshot();
  }();
  vd::EngineSnapshot state = valid;
  std::vector<double> keys(state.contact_keys.size());  // the keys' bits, as the fuzzer's doubles
  if (!keys.empty()) std::memcpy(keys.data(), state.contact_keys.data(), keys.size() * sizeof(double));
  std::vector<std::vector<double>*> parts{&state.grains, &state.contact_shear_m, &keys};
  for (vd::NamedState& b : state.boundaries) parts.push_back(&b.values);
  apply_part_edits<std::uint16_t>(data, size, parts);
  state.contact_keys.assign(keys.size(), 0);  // any 64-bit pattern
  if (!keys.empty()) std::memcpy(state.contact_keys.data(), keys.data(), keys.size() * sizeof(double));
  vd::World w = three_grains();
  try {
    w.engine->restore(state);
  } catch (const std::invalid_argument&) {
    return 0;
  }
  try {
    w.engine->run(20);
  } catch (const vd::StabilityError&) {
  }
  return 0;
}
