// A run's checkpoint file: everything a run needs to continue bit for bit, as named HDF5
// datasets that h5ls lists. Layout (format version EngineSnapshot::kVersion):
//   /                 attributes: creator, format_version, engine_version, scene_file,
//                     scene_toml, duration_s, sample_every_steps, run_id (the output's too:
//                     a checkpoint resumes only the run that wrote it), output (that
//                     output's absolute path: another output's run will not overwrite it)
//   /engine           attributes: step, list_builds, sorts, contact_work_j, wall_work_j
//   /engine/grains    (N, 18) float64 by grain id, attribute `columns` (EngineSnapshot)
//   /engine/contacts/lower_id, higher_id  (n,) int64; shear_m (n, 3) float64
//   /engine/boundaries/NAME   one per boundary ("walls", "blade"), float64
//   /observers/NAME           one per observer (ObserverSet::save), float64
//   /runner           attributes: the runner's counters
// Every dataset carries the CRC-32 of its bytes; reading checks each shape and checksum
// before it uses a number, and names the file and the part it refuses.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "kernel/engine_snapshot.hpp"
#include "tools/scene.hpp"

namespace vd {

// the runner's own counters, in run steps (0 .. steps), saved with every checkpoint
struct RunCounters {
  std::uint64_t done = 0;  // steps of the run completed
  std::uint64_t next_sample = 0, next_snapshot = 0, next_checkpoint = 0;
  double wall_s = 0;          // time-loop wall seconds of all the run's earlier segments (before each resume)
  std::uint64_t segments = 0;  // segments before this one
};

struct Checkpoint {
  std::string scene_file, scene_toml, engine_version;
  std::string run_id;  // drawn when the run starts; its output's /parameters carry it too
  std::string output;  // the absolute path of the output it resumes
  double duration_s = 0;
  std::uint64_t sample_every_steps = 0;
  EngineSnapshot engine;
  std::vector<NamedState> observers;
  RunCounters counters;
};

// written as PATH.part, then renamed: a checkpoint that exists is whole
void write_checkpoint(const std::string& path, const Scene& s, const Checkpoint& c);
// refuses (std::runtime_error naming the file and the part) a missing, foreign, older,
// truncated or altered checkpoint, or one written for another scene or engine version
Checkpoint read_checkpoint(const std::string& path, const Scene& s);
// the run a checkpoint belongs to: none if it is missing or unreadable; an empty run_id if it
// was written before runs had ids, an empty output before checkpoints named their output
struct CheckpointOwner {
  std::string run_id, output;
};
std::optional<CheckpointOwner> checkpoint_owner(const std::string& path);

}  // namespace vd
