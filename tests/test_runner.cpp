// The runner as the paper's instrument: a run stopped at a scheduled checkpoint and resumed
// ends bit for bit where the uninterrupted run does, observers and output included; the
// observers' memory does not grow with the run; SIGINT stops the binary cleanly with a
// checkpoint it can resume from.
#include <gtest/gtest.h>
#include <signal.h>
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>
#include <zlib.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <random>
#include <thread>

#include "observables/h5.hpp"
#include "observables/observer_set.hpp"
#include "tools/file_lock.hpp"
#include "tools/runner.hpp"
#include "tools/scene.hpp"
#include "tests/scene_text.hpp"

namespace vd {
namespace {

namespace fs = std::filesystem;

// 200 grains in a 40 mm container with the blade, vibrated hard enough to move the probe
const std::string kScene = R"(
[scene]
name = "runner"
seed = 5

[container]
radius_m = 0.02
height_m = 0.04
funnel_depth_m = 0.005
material = "plexiglas"

[vibration]
frequency_hz = 200.0
gamma = 30.0

[blade]
z_bottom_m = 0.006

[grains]
count = 200
diameter_m = 0.004
density_kg_m3 = 8057.2
material = "steel"

)" + testing::kSteelInPlexiglas + R"(
[time]
dt_s = 1.35e-5
duration_s = 0.4

[observers]
snapshot_every_s = 0.1
)";

class Runner : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("vd_runner_" + std::to_string(::getpid()) + "_" +
                                         ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  std::string write(const std::string& name, const std::string& text) {
    std::ofstream(path(name)) << text;
    return path(name);
  }
  void expect_resume_is_bitwise(const std::string& extra_time);
  fs::path dir_;
};

// every dataset under `group`, by path, as doubles
void collect(hid_t parent, const std::string& group, std::map<std::string, std::vector<double>>& out) {
  h5::Handle g = h5::open_group(parent, group);
  for (const std::string& m : h5::members(g.id())) {
    const std::string p = group + "/" + m;
    if (h5::is_group(parent, p)) {
      collect(parent, p, out);
    } else {
      std::vector<std::size_t> dims;
      out[p] = h5::read_dataset(parent, p, dims);
    }
  }
}

std::map<std::string, std::vector<double>> datasets(const std::string& file) {
  h5::Handle f = h5::open_file_read(file);
  std::map<std::string, std::vector<double>> out;
  for (const char* g : {"results", "state", "observables", "particles"}) collect(f.id(), g, out);
  return out;
}

bool bitwise_equal(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

// the scene of kScene with a checkpoint halfway, stopped there, resumed: bitwise the
// uninterrupted run; `extra_time` goes into [time]
void Runner::expect_resume_is_bitwise(const std::string& extra_time) {
  // longer than the slow component's window (1.35 s), so that every observer has output
  std::string text = kScene + "\n[checkpoint]\nevery_s = 0.8\n";
  text.replace(text.find("duration_s = 0.4"), 16, "duration_s = 1.6\n" + extra_time);
  const Scene s = load_scene(write("scene.toml", text));
  const std::uint64_t half = 59300;  // 0.8 s in whole samples of 100 steps
  RunOptions full;
  full.out = path("full.h5");
  full.handle_signals = false;
  ASSERT_EQ(run_scene(s, full, nullptr), 0);
  EXPECT_FALSE(fs::exists(full.out + ".checkpoint"));  // a complete run leaves none

  RunOptions part = full;
  part.out = path("part.h5");
  part.stop_after_steps = half;
  ASSERT_EQ(run_scene(s, part, nullptr), kExitInterrupted);
  ASSERT_TRUE(fs::exists(part.out + ".checkpoint"));
  {
    h5::Handle c = h5::open_file_read(part.out + ".checkpoint");
    EXPECT_EQ(h5::read_int64_attribute(h5::open_group(c.id(), "runner").id(), "done"), static_cast<std::int64_t>(half));
  }
  part.stop_after_steps = 0;
  part.resume = true;
  ASSERT_EQ(run_scene(s, part, nullptr), 0);
  EXPECT_FALSE(fs::exists(part.out + ".checkpoint"));

  const auto a = datasets(full.out), b = datasets(part.out);
  ASSERT_GT(a.size(), 20u);
  for (const char* must : {"results/msd/theta_c/msd", "results/msd/theta/msd", "results/msd/heterogeneity/msd_per_grain",
                           "results/spectrum/omega_s/power", "results/covariance/C_thetac_theta",
                           "results/displacements/theta_i_lag10/density", "state/position_m", "observables/omega_s/value",
                           "observables/crystalline_fraction/value"})
    EXPECT_TRUE(a.count(must)) << must;
  for (const auto& [name, values] : a) {
    ASSERT_TRUE(b.count(name)) << name;
    EXPECT_TRUE(bitwise_equal(values, b.at(name))) << name << ": " << values.size() << " vs " << b.at(name).size() << " values";
  }
  EXPECT_EQ(a.size(), b.size());
}

TEST_F(Runner, ResumedAtAScheduledCheckpointIsBitwiseTheUninterruptedRun) { expect_resume_is_bitwise(""); }

// the resolved scheme keeps per-contact state beyond the shear (the other forces' last part),
// which a rebuild at the checkpoint resets on both sides
TEST_F(Runner, ResumedResolvedRunIsBitwiseTheUninterruptedRun) { expect_resume_is_bitwise("collision = \"resolved\""); }

TEST_F(Runner, ResumeRefusesAnotherScene) {
  const std::string scene = write("scene.toml", kScene);
  RunOptions o;
  o.out = path("out.h5");
  o.handle_signals = false;
  o.stop_after_steps = 100;
  ASSERT_EQ(run_scene(load_scene(scene), o, nullptr), kExitInterrupted);
  std::string other = kScene;
  other.replace(other.find("gamma = 30.0"), 12, "gamma = 20.0");
  o.resume = true;
  o.stop_after_steps = 0;
  try {
    run_scene(load_scene(write("other.toml", other)), o, nullptr);
    ADD_FAILURE() << "resumed another scene";
  } catch (const std::runtime_error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("out.h5.checkpoint: cannot resume"), std::string::npos) << m;
    EXPECT_NE(m.find("another scene"), std::string::npos) << m;
    EXPECT_NE(m.find("gamma = 30.0"), std::string::npos) << m;
  }
}

// A checkpoint resumes only the run that wrote it. A fresh start of the same output killed
// before its first checkpoint leaves the earlier run's (stood in for by copying it back):
// resuming it would stitch the earlier run's state onto the new run's samples, so --resume
// refuses it and --resume-or-start starts afresh. Two outputs sharing a [checkpoint] file
// cannot run at once.
TEST_F(Runner, ACheckpointResumesOnlyTheRunThatWroteIt) {
  const Scene s = load_scene(write("scene.toml", kScene));
  RunOptions o;
  o.out = path("out.h5");
  o.handle_signals = false;
  o.stop_after_steps = 300;
  ASSERT_EQ(run_scene(s, o, nullptr), kExitInterrupted);
  const std::string ckpt = o.out + ".checkpoint";
  EXPECT_TRUE(checkpoint_fits_output(s, o.out));
  fs::copy_file(ckpt, path("earlier.checkpoint"));
  o.stop_after_steps = 100;  // the fresh start
  ASSERT_EQ(run_scene(s, o, nullptr), kExitInterrupted);
  EXPECT_TRUE(checkpoint_fits_output(s, o.out));
  fs::copy_file(path("earlier.checkpoint"), ckpt, fs::copy_options::overwrite_existing);
  EXPECT_FALSE(checkpoint_fits_output(s, o.out));
  o.resume = true;
  o.stop_after_steps = 0;
  try {
    run_scene(s, o, nullptr);
    ADD_FAILURE() << "resumed another run's checkpoint";
  } catch (const std::runtime_error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("out.h5: cannot resume: it holds another run"), std::string::npos) << m;
  }

  const std::string shared = kScene + "\n[checkpoint]\nfile = \"" + path("shared.checkpoint") + "\"\n";  // relative to the working directory
  const Scene t = load_scene(write("shared.toml", shared));
  const FileLock other_run(path("shared.checkpoint"), "the test", "held");
  RunOptions p;
  p.out = path("b.h5");
  p.handle_signals = false;
  try {
    run_scene(t, p, nullptr);
    ADD_FAILURE() << "ran onto a checkpoint file another run holds";
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("shared.checkpoint: another run is writing it"), std::string::npos) << e.what();
  }
}

// Two outputs sharing a [checkpoint] file one after the other: the second would overwrite
// the first's progress at its first checkpoint, so it is refused while the first could still
// resume, and runs once that progress is nothing to keep: the first output started again
// (under another checkpoint file), or gone
TEST_F(Runner, ARunDoesNotOverwriteAnotherOutputsCheckpoint) {
  const std::string shared = kScene + "\n[checkpoint]\nfile = \"" + path("shared.checkpoint") + "\"\n";
  const Scene t = load_scene(write("shared.toml", shared));
  RunOptions a;
  a.out = path("a.h5");
  a.handle_signals = false;
  a.stop_after_steps = 200;
  ASSERT_EQ(run_scene(t, a, nullptr), kExitInterrupted);
  ASSERT_TRUE(checkpoint_fits_output(t, a.out));
  RunOptions b = a;
  b.out = path("b.h5");
  const auto refused = [&](const RunOptions& o, const std::string& owner) {
    try {
      run_scene(t, o, nullptr);
      ADD_FAILURE() << o.out << " overwrote another output's checkpoint";
    } catch (const SceneError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("holds the progress of another output, " + owner), std::string::npos) << m;
      EXPECT_NE(m.find("--resume --out " + owner), std::string::npos) << m;
      EXPECT_NE(m.find("its own [checkpoint] file"), std::string::npos) << m;
    }
    EXPECT_FALSE(fs::exists(o.out)) << "nothing of the refused run is written";
  };
  refused(b, path("a.h5"));
  EXPECT_TRUE(checkpoint_fits_output(t, a.out));  // untouched: the first still resumes
  RunOptions again = a;  // the first output itself starting afresh: its old progress is its own to drop
  again.stop_after_steps = 50;
  ASSERT_EQ(run_scene(t, again, nullptr), kExitInterrupted);
  refused(b, path("a.h5"));

  // the first output started again under its own checkpoint file: the shared one holds
  // progress nothing resumes, and the second runs
  const Scene own = load_scene(write("own.toml", kScene + "\n[checkpoint]\nfile = \"" + path("own.checkpoint") + "\"\n"));
  ASSERT_EQ(run_scene(own, again, nullptr), kExitInterrupted);
  EXPECT_FALSE(checkpoint_fits_output(t, a.out));
  ASSERT_EQ(run_scene(t, b, nullptr), kExitInterrupted);
  EXPECT_TRUE(checkpoint_fits_output(t, b.out));
  // a third output is refused while the second could resume, and runs once it is gone
  RunOptions c = a;
  c.out = path("c.h5");
  refused(c, path("b.h5"));
  fs::remove(b.out);
  EXPECT_EQ(run_scene(t, c, nullptr), kExitInterrupted);
  EXPECT_TRUE(checkpoint_fits_output(t, c.out));
}

// A checkpoint is named parts (h5ls lists them). One whose bytes changed (a grain's value, an
// observer's, a boundary's), a part of the wrong shape with a forged checksum, an older
// layout and a foreign file are each refused, naming the part, before anything is restored.
TEST_F(Runner, ResumeRefusesAnAlteredCheckpoint) {
  const std::string scene = write("scene.toml", kScene);
  RunOptions o;
  o.out = path("out.h5");
  o.handle_signals = false;
  o.stop_after_steps = 100;
  ASSERT_EQ(run_scene(load_scene(scene), o, nullptr), kExitInterrupted);
  const std::string ckpt = path("out.h5.checkpoint");
  fs::copy_file(ckpt, ckpt + ".good");
  o.resume = true;
  o.stop_after_steps = 0;
  const auto refused = [&](const std::string& change, const std::function<void(hid_t)>& alter, const std::string& says) {
    fs::copy_file(ckpt + ".good", ckpt, fs::copy_options::overwrite_existing);
    {
      h5::Handle f = h5::open_file_rw(ckpt);
      alter(f.id());
    }
    try {
      run_scene(load_scene(scene), o, nullptr);
      ADD_FAILURE() << "resumed a checkpoint with " << change;
    } catch (const std::runtime_error& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("out.h5.checkpoint: "), std::string::npos) << m;
      EXPECT_NE(m.find(says), std::string::npos) << change << ": " << m;
    }
  };
  const auto overwrite = [](hid_t f, const std::string& part, std::size_t k, double value) {
    std::vector<std::size_t> dims;
    std::vector<double> v = h5::read_dataset(f, part, dims);
    v.at(k) = value;
    h5::Handle d = h5::open_dataset(f, part);
    H5Dwrite(d.id(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  };
  for (const char* part : {"engine/grains", "engine/boundaries/walls", "observers/set", "observers/angles"})
    refused(std::string("an altered ") + part, [&](hid_t f) { overwrite(f, part, 3, std::nan("")); },
            std::string("dataset ") + part + " is altered");
  // a shorter grains table whose checksum was forged: the shape is checked against the scene
  refused("a forged, shorter grains table", [](hid_t f) {
    std::vector<std::size_t> dims;
    std::vector<double> v = h5::read_dataset(f, "engine/grains", dims);
    v.resize(v.size() - 18);
    h5::remove(f, "engine/grains");
    h5::write_dataset(f, "engine/grains", v, v.size() / 18, 18);
    h5::write_attribute(h5::open_dataset(f, "engine/grains").id(), "crc32",
                        static_cast<std::int64_t>(::crc32(0L, reinterpret_cast<const Bytef*>(v.data()),
                                                          static_cast<uInt>(v.size() * sizeof(double)))));
  }, "grains' rows");
  refused("a forged heterogeneity grain beyond the bed", [](hid_t f) {
    std::vector<std::size_t> dims;
    std::vector<double> v = h5::read_dataset(f, "observers/set", dims);
    v.at(1) = 1e6;  // after the sample count, the first picked grain's id
    h5::Handle d = h5::open_dataset(f, "observers/set");
    H5Dwrite(d.id(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
    H5Adelete(d.id(), "crc32");
    h5::write_attribute(d.id(), "crc32", static_cast<std::int64_t>(::crc32(0L, reinterpret_cast<const Bytef*>(v.data()),
                                                                           static_cast<uInt>(v.size() * sizeof(double)))));
  }, "is not one of the bed's");
  refused("an observer part missing", [](hid_t f) { h5::remove(f, "observers/angles"); }, "no dataset observers/angles");
  refused("the older flat layout", [](hid_t f) { H5Adelete(f, "format_version"); }, "format version 3; this build reads version 4");
  refused("another program's file", [](hid_t f) {
    H5Adelete(f, "creator");
    h5::write_attribute(f, "creator", std::string("someone else"));
  }, "not a vibrodem checkpoint");
  fs::rename(ckpt + ".good", ckpt);
  EXPECT_EQ(run_scene(load_scene(scene), o, nullptr), 0);  // the unaltered one resumes
}

// a bed of grains on a slowly turning, jittered ring: something for every observer
GrainState ring(int n) {
  GrainState g;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * M_PI * i / n;
    g.add(0.015 * std::cos(a), 0.015 * std::sin(a), 0.002 + 0.004 * (i % 5), 0.002, 2.7e-4, 0);
  }
  return g;
}

void move(GrainState& g, std::mt19937_64& rng, double t) {
  std::normal_distribution<double> d(0.0, 1e-4);
  for (std::size_t i = 0; i < g.size(); ++i) {
    const double c = std::cos(1e-3), s = std::sin(1e-3);
    const double x = g.x[i], y = g.y[i];
    g.x[i] = c * x - s * y + d(rng);
    g.y[i] = s * x + c * y + d(rng);
    g.vx[i] = -g.y[i] + d(rng);
    g.vy[i] = g.x[i] + d(rng);
    g.vz[i] = std::sin(t + i);
  }
}

TEST_F(Runner, ObserverMemoryDoesNotGrowWithTheRun) {
  ObserverConfig c;
  c.has_probe = true;
  c.sample_every_steps = 100;
  c.duration_s = 1e4;  // the production scale of lags and frequencies
  c.container_radius_m = 0.02;
  c.container_height_m = 0.04;
  c.funnel_depth_m = 0.005;
  const auto state_size = [&](int samples) {
    GrainState g = ring(200);
    ObserverSet set(c, g);
    std::mt19937_64 rng(7);
    const SeriesSink none = [](const std::string&, std::uint64_t, double, const double*, std::size_t, const std::string&) {};
    for (int k = 0; k < samples; ++k) {
      move(g, rng, k * c.sample_interval_s());
      set.sample(g, static_cast<std::uint64_t>(k) * 100, k * c.sample_interval_s(), 0.0,
                 ProbeReading{1e-3 * k, std::sin(1e-2 * k)}, none);
    }
    EXPECT_EQ(set.samples(), static_cast<std::uint64_t>(samples));
    const std::vector<NamedState> state = set.save();
    // and the state reloads into a fresh set
    ObserverSet again(c, ring(200));
    again.load(state, (samples - 1) * c.sample_interval_s());
    const std::vector<NamedState> state2 = again.save();
    std::size_t size = 0;
    EXPECT_EQ(state.size(), state2.size());
    for (std::size_t k = 0; k < state.size() && k < state2.size(); ++k) {
      EXPECT_EQ(state[k].name, state2[k].name);
      EXPECT_TRUE(bitwise_equal(state[k].values, state2[k].values)) << state[k].name;
      size += state[k].values.size();
    }
    return size;
  };
  // past every displacement histogram's pilot (1000 displacements at lags up to 1000)
  const std::size_t l = state_size(2500), l10 = state_size(25000);
  EXPECT_EQ(l, l10);
  std::printf("observer state: %zu doubles (%.1f MB) for N = 200 after 2500 and 25000 samples\n", l, l * 8e-6);
}

// SIGTERM during the fill stops it within a few ms of pouring and exits 143 with nothing
// written; a second run onto the output of a running one is refused, not let truncate it
TEST_F(Runner, SigtermDuringTheFillAndASecondRunOntoTheSameOutput) {
  std::string text = kScene;
  text.replace(text.find("count = 200"), 11, "count = 1500");  // a pour of several seconds
  text.replace(text.find("radius_m = 0.02"), 15, "radius_m = 0.045");
  text.replace(text.find("height_m = 0.04"), 15, "height_m = 0.2");
  const std::string scene = write("scene.toml", text);
  const std::string out = path("fill.h5"), log = path("fill.log");
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, 1);
    dup2(fd, 2);
    execl(VD_RUNNER, VD_RUNNER, "run", scene.c_str(), "--out", out.c_str(), "--threads", "1", static_cast<char*>(nullptr));
    _exit(127);
  }
  for (int i = 0; i < 600 && !fs::exists(out + ".lock"); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_TRUE(fs::exists(out + ".lock"));
  const std::string second = path("second.log");
  const int rc = std::system((std::string(VD_RUNNER) + " run " + scene + " --out " + out + " > " + second + " 2>&1").c_str());
  EXPECT_EQ(WEXITSTATUS(rc), 2);
  std::ifstream s2(second);
  const std::string t2((std::istreambuf_iterator<char>(s2)), std::istreambuf_iterator<char>());
  EXPECT_NE(t2.find("another run is writing it"), std::string::npos) << t2;
  kill(pid, SIGTERM);
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  std::ifstream in(log);
  const std::string t((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_TRUE(WIFEXITED(status)) << t;
  EXPECT_EQ(WEXITSTATUS(status), 143) << t;
  EXPECT_NE(t.find("stopped during the fill"), std::string::npos) << t;
  EXPECT_FALSE(fs::exists(out)) << t;
  EXPECT_FALSE(fs::exists(out + ".checkpoint"));
}

// --out onto the run's own inputs is refused, whether given relative or absolute
TEST_F(Runner, TheOutputMayNotBeTheScenesOwnInput) {
  const std::string scene = write("scene.toml", kScene);
  const std::string relative = (dir_.filename() / "scene.toml").string();  // from the directory above
  for (const std::string& out : {scene, relative}) {
    const std::string cmd = "cd " + dir_.parent_path().string() + " && " + VD_RUNNER + " run " + relative + " --out " + out +
                            " > " + path("out.log") + " 2>&1";
    EXPECT_EQ(WEXITSTATUS(std::system(cmd.c_str())), 2) << out;
    std::ifstream in(path("out.log"));
    const std::string t((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_NE(t.find("would overwrite its own input"), std::string::npos) << t;
  }
  EXPECT_EQ(std::ifstream(scene).peek(), '\n');  // the scene is untouched
}

// the binary, interrupted by SIGINT mid-run, exits 130 with a checkpoint and a readable
// output, and --resume completes the run
TEST_F(Runner, SigintWritesACheckpointAndResumeCompletes) {
  std::string text = kScene;
  text.replace(text.find("duration_s = 0.4"), 16, "duration_s = 6.0");
  const std::string scene = write("scene.toml", text);
  const std::string out = path("run.h5"), log = path("run.log"), log2 = path("resume.log");
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, 1);
    dup2(fd, 2);
    // one thread: two would wait on each other at every barrier if the machine is busy
    execl(VD_RUNNER, VD_RUNNER, "run", scene.c_str(), "--out", out.c_str(), "--threads", "1", static_cast<char*>(nullptr));
    _exit(127);
  }
  // wait for the time loop to start, then ~1 s more
  const auto started = std::chrono::steady_clock::now();
  for (;;) {
    std::ifstream in(log);
    const std::string t((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (t.find("run: ") != std::string::npos) break;
    ASSERT_LT(std::chrono::steady_clock::now() - started, std::chrono::seconds(30)) << t;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  std::this_thread::sleep_for(std::chrono::seconds(1));
  kill(pid, SIGINT);
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  std::ifstream in(log);
  const std::string t((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_TRUE(WIFEXITED(status)) << t;
  EXPECT_EQ(WEXITSTATUS(status), 130) << t;
  EXPECT_NE(t.find("interrupted at t = "), std::string::npos) << t;
  EXPECT_NE(t.find("--resume"), std::string::npos) << t;
  ASSERT_TRUE(fs::exists(out + ".checkpoint")) << t;
  EXPECT_FALSE(fs::exists(out + ".checkpoint.part"));
  {  // the output records how the run was started
    h5::Handle f = h5::open_file_read(out);
    h5::Handle params = h5::open_group(f.id(), "parameters");
    const std::string cmd = h5::read_string_attribute(params.id(), "command_line");
    EXPECT_NE(cmd.find(" run " + scene + " --out " + out), std::string::npos) << cmd;
    EXPECT_EQ(h5::read_double_attribute(params.id(), "duration_s"), 6.0);
  }
  double stopped_at = 0;
  {
    h5::Handle f = h5::open_file_read(out);
    std::size_t rows = 0, cols = 0;
    const auto time = h5::read_dataset(f.id(), "observables/omega_c/time", rows, cols);
    ASSERT_GT(rows, 10u);
    stopped_at = time.back();
    EXPECT_GT(stopped_at, 0.0);
    EXPECT_LT(stopped_at, 6.0);
    EXPECT_FALSE(h5::exists(f.id(), "results"));
  }
  const int rc = std::system((std::string(VD_RUNNER) + " run " + scene + " --out " + out + " --resume --threads 1 > " + log2 + " 2>&1").c_str());
  std::ifstream in2(log2);
  const std::string t2((std::istreambuf_iterator<char>(in2)), std::istreambuf_iterator<char>());
  ASSERT_EQ(WEXITSTATUS(rc), 0) << t2;
  EXPECT_NE(t2.find("resumed from"), std::string::npos) << t2;
  EXPECT_FALSE(fs::exists(out + ".checkpoint"));
  h5::Handle f = h5::open_file_read(out);
  std::size_t rows = 0, cols = 0;
  const auto time = h5::read_dataset(f.id(), "observables/omega_c/time", rows, cols);
  EXPECT_EQ(rows, 4445u);  // every 100 steps of 444444, from step 0
  for (std::size_t i = 1; i < rows; ++i) ASSERT_GT(time[i], time[i - 1]) << i;  // no gap, no repeat
  h5::Handle st = h5::open_group(f.id(), "state");
  EXPECT_NEAR(h5::read_double_attribute(st.id(), "time_s"), 6.0, 1.35e-5);
  EXPECT_EQ(h5::read_string_attribute(h5::open_dataset(st.id(), "velocity_m_s").id(), "unit_si"), "m s-1");
  EXPECT_TRUE(h5::exists(f.id(), "results/msd/theta_c/msd"));
}

// the stability guard through the runner: one grain fired at the funnel floor at 30 m/s
// sinks into it by most of its radius (Hertz: 85 % at that speed); the run stops with
// status 3, names the grain and keeps the faulty state beside the checkpoint
TEST_F(Runner, UnstableRunStopsWithTheGrainAndTheStep) {
  std::string text = kScene;
  text.replace(text.find("count = 200"), std::string("count = 200").size(), "initial_csv = \"fast.csv\"");
  text.replace(text.find("[blade]\nz_bottom_m = 0.006\n"), std::string("[blade]\nz_bottom_m = 0.006\n").size(), "");
  write("fast.csv", "x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s\n0.01,0,0.02,0,0,-30\n");
  const std::string scene = write("fast.toml", text);
  const std::string out = (dir_ / "fast.h5").string(), log = (dir_ / "fast.log").string();
  const int rc = std::system((std::string(VD_RUNNER) + " run " + scene + " --out " + out + " > " + log + " 2>&1").c_str());
  EXPECT_EQ(WEXITSTATUS(rc), 3);
  std::ifstream in(log);
  const std::string said((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(said.find("grain 1 overlaps a wall"), std::string::npos) << said;
  EXPECT_NE(said.find("at step"), std::string::npos) << said;
  // the faulty state as it is, readable, and the output up to the last sample
  ASSERT_TRUE(fs::exists(out + ".unstable.h5")) << said;
  h5::Handle f = h5::open_file_read(out + ".unstable.h5");
  EXPECT_TRUE(h5::exists(f.id(), "state/position_m"));
  h5::Handle o = h5::open_file_read(out);
  EXPECT_TRUE(h5::exists(o.id(), "observables"));
}

}  // namespace
}  // namespace vd
