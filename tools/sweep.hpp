// A sweep: a grid of scenes made from base scenes by setting dotted keys, each point a
// directory that a worker runs to completion, interrupted or not.
//
// SWEEP.toml:
//   [sweep]  name, base = "scene.toml", relative to the file; a list of files or a table
//            { label = "file" } makes the base scenes an axis; order = [axes, outermost first]
//   [axes]   "dotted.key" = [values ...]        the points are the product of the axes
//   [variants] NAME = { "dotted.key" = value, ... }   an axis "variant" of named sets of keys
//   [set]    "dotted.key" = value               applied to every point
//   [[when]] match = { "dotted.key" = v or [v ...] }, set = { "dotted.key" = value }
//            applied, in order, to the points whose values match (a step that depends on N)
//   [[exclude]] "dotted.key" = v or [v ...]     the points matching every key are left out
//   [[defer]]   "dotted.key" = v or [v ...]     the points matching every key run after the rest
// A dotted key walks tables, and arrays of tables by index ("contact.1.gamma_n_per_s_m"); the
// key "base" in a match or an exclude is the base's label (a file's stem, or its key).
// Points run in the product's order (the last axis fastest): the axes in `order` first, the
// rest in key order; deferred points last. Names follow the same order of axes. An axis into a table that a base lacks ([blade] of a blade-free base) does
// not apply to that base's points.
//
// The layout of DIR:
//   DIR/sweep.toml                     the sweep file the points were made from
//   DIR/points/POINT/scene.toml        the point's complete scene (its [scene] name = POINT)
//   DIR/points/POINT/run.h5            the run's H5MD output, run.h5.checkpoint while it goes
//   DIR/points/POINT/log.txt           everything the point's runs printed, appended
//   DIR/points/POINT/status            "done", "failed: CAUSE" or "interrupted" (resumable)
//   DIR/points/POINT/progress          steps done, steps, grains, grain-steps/s (while running)
//   DIR/points/POINT/lock              held (flock) by the process running the point
// POINT is "key=value,key=value" over the axes, each key its last dotted part (the whole key
// where two axes share it), the base by its label.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace vd {

struct SweepPoint {
  std::string name;
  std::string scene_text;       // the complete scene, as written to scene.toml
  std::vector<std::pair<std::string, std::string>> axis_values;  // key, value as text
};

struct Sweep {
  std::string file, text, name;
  std::vector<SweepPoint> points;  // validated scenes
};

// Reads SWEEP.toml and makes every point's scene; each is validated as `vibrodem check` does,
// and the first bad one throws SceneError naming the point and the key.
Sweep load_sweep(const std::string& path);

// Writes the points under DIR. An existing DIR must hold a subset of the same points with the
// same scenes (a sweep may only grow); otherwise throws SceneError naming the first point
// that differs. Writes nothing when it throws.
void write_sweep(const Sweep& s, const std::string& dir);

enum class PointState { kPending, kRunning, kDone, kFailed };
struct PointStatus {
  std::string name, dir;
  PointState state = PointState::kPending;
  std::string cause;                 // failed: why; pending: "interrupted" if resumable
  std::uint64_t steps_done = 0, steps = 0, grains = 0;
  double grain_steps_per_s = 0;      // the last progress line's, while running
};
const char* to_string(PointState s);

// the points of DIR, in name order
std::vector<PointStatus> sweep_status(const std::string& dir);

// Runs one point to completion or to a signal, in this process: resumes from the point's
// checkpoint if it has one, records the outcome in its status file. Returns the run's exit
// code (0 done, 130 / 143 interrupted, 2 bad input, 3 unstable, 1 other failure). In a Slurm
// task (SLURM_JOB_ID set), a SIGTERM asks Slurm to requeue the task before exiting.
int run_point(const std::string& point_dir, int threads);

struct SweepOptions {
  int jobs = 2;                 // points at a time (local)
  int threads_per_point = 1;
  bool retry_failed = false;
  double status_every_s = 30;   // wall seconds between the sweep's progress lines
  std::string self;             // the vibrodem executable the workers run
  double grain_steps_per_s = 2e7;  // per point, for Slurm's time limit
};

// The local backend: a pool of `jobs` worker processes (`vibrodem run-point`), each point's
// output appended to its log.txt; a progress line for the whole sweep. SIGINT / SIGTERM are
// passed to the workers, which checkpoint; rerunning continues. Returns 0 when every point is
// done, 1 if one failed or is not finished (run by another process, or its worker killed),
// 130 / 143 when stopped by a signal.
int run_sweep_local(const Sweep& s, const std::string& dir, const SweepOptions& o,
                    const std::function<void(const std::string&)>& say);

// The Slurm backend: DIR/slurm/sweep.sbatch, one array task per point not yet done, with its
// --cpus-per-task and a time limit from the largest point's grain-steps at
// o.grain_steps_per_s (x 1.5, + 10 min). The point runs as a job step (srun), so that a
// SIGTERM from Slurm (5 min before the limit, preemption, scancel --signal=TERM) reaches it:
// it checkpoints and requeues its task. Returns the script's path.
std::string write_slurm_script(const Sweep& s, const std::string& dir, const SweepOptions& o);
// sbatch the script; returns the job id (also kept in DIR/slurm/job_id)
std::string submit_slurm(const std::string& dir);
// squeue's view of the sweep's tasks, by point name (empty without squeue or a job)
std::map<std::string, std::string> slurm_states(const std::string& dir);

}  // namespace vd
