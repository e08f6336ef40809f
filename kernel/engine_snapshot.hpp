// The engine's dynamic state in named, typed parts: what a checkpoint holds of the engine
// (tools/checkpoint_file writes each part as its own HDF5 dataset). Engine::restore() checks
// every part's shape and values before it changes anything.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "kernel/contact_history.hpp"

namespace vd {

// one component's state as flat numbers, under its name (a boundary's, an observer's)
struct NamedState {
  std::string name;
  std::vector<double> values;
};

struct EngineSnapshot {
  // the layout's version: 4 is the first of named parts (1-3 were one flat array)
  static constexpr int kVersion = 4;
  // a grain's row: its state and the forces of the snapshot's step (the resolved scheme's
  // excess force included), in SI units
  static constexpr std::array<const char*, 18> kGrainColumns = {
      "x_m", "y_m", "z_m", "vx_m_s", "vy_m_s", "vz_m_s", "wx_rad_s", "wy_rad_s", "wz_rad_s",
      "fx_n", "fy_n", "fz_n", "tx_n_m", "ty_n_m", "tz_n_m", "excess_fx_n", "excess_fy_n", "excess_fz_n"};

  std::uint64_t step = 0, list_builds = 0, sorts = 0;
  std::vector<double> grains;                // one row of kGrainColumns per grain, by permanent id
  std::vector<PairKey> contact_keys;         // the touching pairs (ContactHistory's keys)
  std::vector<double> contact_shear_m;       // their shear displacements, 3 per pair
  std::vector<NamedState> boundaries;        // one per boundary, in the engine's order
  double contact_work_j = 0, wall_work_j = 0;  // the cumulative work up to the snapshot
};

}  // namespace vd
