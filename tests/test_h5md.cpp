// The H5MD writer: what it writes is read back with the h5 wrappers (layout, values, the grains
// in permanent-id order after a permutation), a resumed file is cut back to the resume step and
// continues, a file from another scene or engine version is refused, and the XDMF companion
// names the snapshots.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "observables/h5.hpp"
#include "observables/h5md_writer.hpp"

namespace vd {
namespace {

namespace fs = std::filesystem;

std::string temp_path(const std::string& name) {
  return (fs::temp_directory_path() / ("vd_test_h5md_" + std::to_string(::getpid()) + "_" + name)).string();
}

H5mdMetadata meta() {
  H5mdMetadata m;
  m.creator_version = "0.1.0-test";
  m.scene_file = "scenes/test.toml";
  m.scene_toml = "[scene]\nname = \"h5md test\"\n";
  return m;
}

// four grains whose state encodes (snapshot k, id i, component c) so every value is checkable
GrainState grains() {
  GrainState g;
  for (int i = 0; i < 4; ++i) g.add(0.0, 0.0, 0.0, 0.001 * (i + 1), 0.01 * (i + 1), i % 2);
  // slots no longer follow ids: the writer must write by id
  g.permute({2, 0, 3, 1});
  return g;
}
double code(int k, std::uint32_t id, int c, int quantity) {
  return quantity * 1000.0 + k * 100.0 + id * 10.0 + c;
}
void set_snapshot(GrainState& g, int k) {
  for (std::size_t s = 0; s < g.size(); ++s) {
    const std::uint32_t i = g.id[s];
    g.x[s] = code(k, i, 0, 0); g.y[s] = code(k, i, 1, 0); g.z[s] = code(k, i, 2, 0);
    g.vx[s] = code(k, i, 0, 1); g.vy[s] = code(k, i, 1, 1); g.vz[s] = code(k, i, 2, 1);
    g.wx[s] = code(k, i, 0, 2); g.wy[s] = code(k, i, 1, 2); g.wz[s] = code(k, i, 2, 2);
  }
}

// 3 snapshots at steps 0, 100, 200; series sampled at steps 0, 10, ..., 290
void write_sample(const std::string& path) {
  H5mdWriter w(path, meta());
  GrainState g = grains();
  for (int k = 0; k < 3; ++k) {
    set_snapshot(g, k);
    w.append_snapshot(100 * k, 0.5 * k, g);
  }
  w.set_series_columns("energy_budget", {"work_j", "dissipated_j", "kinetic_j"});
  for (int j = 0; j < 30; ++j) {
    const double s = j * 0.25;
    const double v[3] = {double(j), 2.0 * j, 3.0 * j};
    w.append_series("theta_c", 10 * j, 0.05 * j, &s, 1, "rad");
    w.append_series("energy_budget", 10 * j, 0.05 * j, v, 3, "J");
  }
  w.write_result("msd", "theta_c", {1, 2, 3, 4, 5, 6}, 3, 2, "rad^2", "lag_s, msd");
  w.write_result("msd", "theta_c", {1, 2, 3, 4}, 2, 2, "rad^2", "overwritten");
  w.flush();
}

TEST(H5md, LayoutAndValues) {
  const std::string path = temp_path("layout.h5");
  write_sample(path);
  h5::Handle f = h5::open_file_read(path);
  {
    h5::Handle h = h5::open_group(f.id(), "h5md");
    EXPECT_EQ(h5::read_int32_array_attribute(h.id(), "version"), (std::vector<std::int32_t>{1, 1}));
    EXPECT_EQ(h5::read_string_attribute(h5::open_group(h.id(), "author").id(), "name"), "vibrodem user");
    h5::Handle c = h5::open_group(h.id(), "creator");
    EXPECT_EQ(h5::read_string_attribute(c.id(), "name"), "vibrodem");
    EXPECT_EQ(h5::read_string_attribute(c.id(), "version"), "0.1.0-test");
    h5::Handle p = h5::open_group(f.id(), "parameters");
    EXPECT_EQ(h5::read_string_attribute(p.id(), "scene_toml"), meta().scene_toml);
    EXPECT_EQ(h5::read_string_attribute(p.id(), "scene_file"), "scenes/test.toml");
    EXPECT_EQ(h5::read_string_attribute(p.id(), "engine_version"), "0.1.0-test");
    h5::Handle box = h5::open_group(f.id(), "particles/grains/box");
    EXPECT_EQ(h5::read_int64_attribute(box.id(), "dimension"), 3);
    EXPECT_EQ(h5::read_string_array_attribute(box.id(), "boundary"),
              (std::vector<std::string>{"none", "none", "none"}));
  }
  const char* elements[] = {"position", "velocity", "spin"};
  for (int q = 0; q < 3; ++q) {
    const std::string e = std::string("particles/grains/") + elements[q];
    EXPECT_EQ(h5::read_int64_dataset(f.id(), e + "/step"), (std::vector<std::int64_t>{0, 100, 200}));
    std::vector<std::size_t> dims;
    EXPECT_EQ(h5::read_dataset(f.id(), e + "/time", dims), (std::vector<double>{0.0, 0.5, 1.0}));
    const std::vector<double> v = h5::read_dataset(f.id(), e + "/value", dims);
    ASSERT_EQ(dims, (std::vector<std::size_t>{3, 4, 3}));
    for (int k = 0; k < 3; ++k)
      for (std::uint32_t i = 0; i < 4; ++i)
        for (int c = 0; c < 3; ++c) EXPECT_EQ(v[(k * 4 + i) * 3 + c], code(k, i, c, q)) << e;
    h5::Handle d = h5::open_dataset(f.id(), e + "/value");
    EXPECT_FALSE(h5::has_attribute(d.id(), "unit"));
    EXPECT_TRUE(h5::has_attribute(d.id(), "unit_si"));
  }
  EXPECT_EQ(h5::read_string_attribute(h5::open_dataset(f.id(), "particles/grains/position/value").id(), "unit_si"), "m");
  std::size_t rows = 0, cols = 0;
  EXPECT_EQ(h5::read_dataset(f.id(), "particles/grains/radius", rows, cols),
            (std::vector<double>{0.001, 0.002, 0.003, 0.004}));
  EXPECT_EQ(h5::read_dataset(f.id(), "particles/grains/mass", rows, cols),
            (std::vector<double>{0.01, 0.02, 0.03, 0.04}));
  EXPECT_EQ(h5::read_int64_dataset(f.id(), "particles/grains/material"), (std::vector<std::int64_t>{0, 1, 0, 1}));

  const std::vector<double> theta = h5::read_dataset(f.id(), "observables/theta_c/value", rows, cols);
  ASSERT_EQ(rows, 30u);
  EXPECT_EQ(cols, 1u);
  for (std::size_t j = 0; j < 30; ++j) EXPECT_EQ(theta[j], j * 0.25);
  const std::vector<double> energy = h5::read_dataset(f.id(), "observables/energy_budget/value", rows, cols);
  ASSERT_EQ(rows, 30u);
  ASSERT_EQ(cols, 3u);
  for (std::size_t j = 0; j < 30; ++j)
    for (std::size_t c = 0; c < 3; ++c) EXPECT_EQ(energy[j * 3 + c], double(j) * (c + 1));
  const std::vector<std::int64_t> steps = h5::read_int64_dataset(f.id(), "observables/energy_budget/step");
  ASSERT_EQ(steps.size(), 30u);
  EXPECT_EQ(steps[29], 290);
  EXPECT_EQ(h5::read_string_array_attribute(h5::open_dataset(f.id(), "observables/energy_budget/value").id(), "columns"),
            (std::vector<std::string>{"work_j", "dissipated_j", "kinetic_j"}));
  EXPECT_EQ(h5::read_string_attribute(h5::open_dataset(f.id(), "observables/theta_c/value").id(), "unit_si"), "rad");
  EXPECT_EQ(h5::read_string_attribute(h5::open_dataset(f.id(), "observables/theta_c/time").id(), "unit_si"), "s");

  EXPECT_EQ(h5::read_dataset(f.id(), "results/msd/theta_c", rows, cols), (std::vector<double>{1, 2, 3, 4}));
  EXPECT_EQ(rows, 2u);
  EXPECT_EQ(cols, 2u);
  h5::Handle r = h5::open_dataset(f.id(), "results/msd/theta_c");
  EXPECT_EQ(h5::read_string_attribute(r.id(), "description"), "overwritten");
  EXPECT_EQ(h5::read_string_attribute(r.id(), "unit_si"), "rad^2");
  fs::remove(path);
}

TEST(H5md, SeriesBeyondOneChunkAndWidthChecked) {
  const std::string path = temp_path("chunks.h5");
  {
    H5mdWriter w(path, meta());
    for (int j = 0; j < 10000; ++j) {
      const double v = j;
      w.append_series("observables_test/long", j, j * 1e-3, &v, 1, "1");
    }
    const double two[2] = {0, 0};
    EXPECT_THROW(w.append_series("observables_test/long", 10000, 10.0, two, 2, "1"), h5::Error);
  }  // the destructor writes what was not flushed
  h5::Handle f = h5::open_file_read(path);
  std::size_t rows = 0, cols = 0;
  const std::vector<double> v = h5::read_dataset(f.id(), "observables/observables_test/long/value", rows, cols);
  ASSERT_EQ(rows, 10000u);
  for (int j = 0; j < 10000; ++j) ASSERT_EQ(v[j], j);
  fs::remove(path);
}

TEST(H5md, ReopenTruncatesToResumeStepAndContinues) {
  const std::string path = temp_path("reopen.h5");
  write_sample(path);
  {
    // resume at step 150: snapshots 0 and 100 stay, series samples 0..150 (16 of them) stay
    auto w = H5mdWriter::reopen(path, meta(), 150);
    GrainState g = grains();
    set_snapshot(g, 7);
    w->append_snapshot(160, 0.8, g);
    const double s = -1.0, v[3] = {-1, -2, -3};
    w->append_series("theta_c", 160, 0.8, &s, 1, "rad");
    w->append_series("energy_budget", 160, 0.8, v, 3, "J");
    w->flush();
  }
  h5::Handle f = h5::open_file_read(path);
  EXPECT_FALSE(h5::exists(f.id(), "results"));
  EXPECT_EQ(h5::read_int64_dataset(f.id(), "particles/grains/position/step"),
            (std::vector<std::int64_t>{0, 100, 160}));
  std::vector<std::size_t> dims;
  const std::vector<double> pos = h5::read_dataset(f.id(), "particles/grains/spin/value", dims);
  ASSERT_EQ(dims, (std::vector<std::size_t>{3, 4, 3}));
  EXPECT_EQ(pos[(1 * 4 + 3) * 3 + 2], code(1, 3, 2, 2));
  EXPECT_EQ(pos[(2 * 4 + 3) * 3 + 2], code(7, 3, 2, 2));
  EXPECT_EQ(h5::read_dataset(f.id(), "particles/grains/velocity/time", dims), (std::vector<double>{0.0, 0.5, 0.8}));
  const std::vector<std::int64_t> steps = h5::read_int64_dataset(f.id(), "observables/theta_c/step");
  ASSERT_EQ(steps.size(), 17u);
  EXPECT_EQ(steps[15], 150);
  EXPECT_EQ(steps[16], 160);
  std::size_t rows = 0, cols = 0;
  const std::vector<double> e = h5::read_dataset(f.id(), "observables/energy_budget/value", rows, cols);
  ASSERT_EQ(rows, 17u);
  ASSERT_EQ(cols, 3u);
  EXPECT_EQ(e[15 * 3 + 2], 45.0);
  EXPECT_EQ(e[16 * 3 + 2], -3.0);
  EXPECT_EQ(h5::read_dataset(f.id(), "observables/theta_c/time", rows, cols).size(), 17u);
  fs::remove(path);
}

TEST(H5md, ReopenRefusesAnotherSceneOrEngine) {
  const std::string path = temp_path("refuse.h5");
  write_sample(path);
  H5mdMetadata other = meta();
  other.scene_toml += "seed = 2\n";
  try {
    H5mdWriter::reopen(path, other, 100);
    FAIL() << "reopened a file of another scene";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path), std::string::npos) << what;
    EXPECT_NE(what.find("scene_toml"), std::string::npos) << what;
  }
  H5mdMetadata newer = meta();
  newer.creator_version = "0.2.0";
  try {
    H5mdWriter::reopen(path, newer, 100);
    FAIL() << "reopened a file of another engine version";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("0.1.0-test"), std::string::npos) << what;
    EXPECT_NE(what.find("0.2.0"), std::string::npos) << what;
  }
  // refusing leaves the file as it was
  h5::Handle f = h5::open_file_read(path);
  EXPECT_TRUE(h5::exists(f.id(), "results/msd/theta_c"));
  EXPECT_EQ(h5::read_int64_dataset(f.id(), "particles/grains/position/step").size(), 3u);
  fs::remove(path);
}

TEST(H5md, XdmfNamesEverySnapshot) {
  const std::string path = temp_path("xdmf.h5");
  const std::string xdmf = temp_path("xdmf.xdmf");
  write_sample(path);
  write_xdmf(path, xdmf, path);
  std::ifstream in(xdmf);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  std::size_t grids = 0;
  for (std::size_t p = text.find("TopologyType=\"Polyvertex\""); p != std::string::npos;
       p = text.find("TopologyType=\"Polyvertex\"", p + 1))
    ++grids;
  EXPECT_EQ(grids, 3u);
  // the HDF5 file is named relative to the XDMF file (same directory here), each frame by its view
  EXPECT_NE(text.find(fs::path(path).filename().string() + ":/xdmf/frame_2/position"), std::string::npos);
  EXPECT_NE(text.find(":/particles/grains/radius"), std::string::npos);
  EXPECT_NE(text.find("<Time Value=\"0.5\"/>"), std::string::npos);
  // a view reads as its frame
  h5::Handle f = h5::open_file_read(path);
  std::size_t rows = 0, cols = 0;
  const std::vector<double> view = h5::read_dataset(f.id(), "xdmf/frame_2/position", rows, cols);
  std::vector<std::size_t> dims;
  const std::vector<double> all = h5::read_dataset(f.id(), "particles/grains/position/value", dims);
  ASSERT_EQ(dims.size(), 3u);
  ASSERT_EQ(view.size(), dims[1] * dims[2]);
  EXPECT_TRUE(std::equal(view.begin(), view.end(), all.begin() + 2 * dims[1] * dims[2]));
  f.close();
  fs::remove(path);
  fs::remove(xdmf);
}

}  // namespace
}  // namespace vd
