// H5MD 1.1 output: see h5md_writer.hpp for the layout.
//
// Snapshots (low cadence, N x 3 each) are written as they come. Series samples (high
// cadence: one per output interval for a whole run) are buffered per series and written a
// chunk at a time, or at flush(): one H5Dset_extent + H5Dwrite per sample would cost more than
// the observer that produced it. So a file is complete up to its last flush(), as the header
// promises, and not beyond.
//
// What MDAnalysis 2.4's H5MD reader needs, and gets here: it reads the first group under
// /particles (only `grains` here), requires its box group with attribute dimension == 3
// (edges are optional: without them the frames have no dimensions), and position/{value,step,
// time} with value of shape (frames, N, 3); velocity is read too when present, with the same
// frame count. Every member of /observables is read as /observables/KEY/value[frame] at every
// frame, so series names must not nest (KEY must be an element with a value dataset) and a
// series must have at least as many samples as there are snapshots; both hold for the
// runner's series, which are sampled far more often than the snapshots. A `unit` attribute
// must be one of the reader's known strings, which "m" is not: units are in `unit_si`, which
// the reader ignores.
#include "observables/h5md_writer.hpp"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include "observables/disk_reserve.hpp"
#include "observables/h5.hpp"

namespace vd {

namespace {

constexpr const char* kGrains = "particles/grains";
// snapshots are few: small chunks for their step and time
constexpr hsize_t kSnapshotIndexChunk = 64;
constexpr hsize_t kSeriesChunk = 4096;
// chunks of a wide series stay near 1 MiB
constexpr std::size_t kMaxChunkDoubles = 131072;
// the least disk held past the file's end between two flushes
constexpr std::uint64_t kMinHeldBytes = std::uint64_t{8} << 20;

// one H5MD time-dependent element: NAME/{step,time,value}
struct Element {
  h5::Handle step, time, value;
};

Element create_element(hid_t parent, const std::string& name, const std::vector<hsize_t>& inner,
                       hsize_t index_chunk, hsize_t value_chunk, const std::string& unit_si) {
  h5::Handle g = h5::require_group(parent, name);
  Element e;
  e.step = h5::create_extensible(g.id(), "step", H5T_NATIVE_INT64, {}, index_chunk);
  e.time = h5::create_extensible(g.id(), "time", H5T_NATIVE_DOUBLE, {}, index_chunk);
  h5::write_attribute(e.time.id(), "unit_si", std::string("s"));
  e.value = h5::create_extensible(g.id(), "value", H5T_NATIVE_DOUBLE, inner, value_chunk);
  h5::write_attribute(e.value.id(), "unit_si", unit_si);
  return e;
}

Element open_element(hid_t parent, const std::string& name) {
  h5::Handle g = h5::open_group(parent, name);
  return {h5::open_dataset(g.id(), "step"), h5::open_dataset(g.id(), "time"),
          h5::open_dataset(g.id(), "value")};
}

// Cuts every element under `path` (recursively) back to its samples with step <= last.
void truncate_elements(hid_t file, const std::string& path, std::int64_t last) {
  if (!h5::is_group(file, path)) return;
  h5::Handle g = h5::open_group(file, path);
  if (h5::exists(g.id(), "step") && h5::exists(g.id(), "value") && !h5::is_group(g.id(), "step")) {
    const std::vector<std::int64_t> steps = h5::read_int64_dataset(g.id(), "step");
    // steps only grow, but a sample past `last` ends the kept range even if one is not
    const auto keep = static_cast<std::size_t>(
        std::find_if(steps.begin(), steps.end(), [&](std::int64_t s) { return s > last; }) -
        steps.begin());
    for (const char* member : {"step", "time", "value"}) {
      if (!h5::exists(g.id(), member)) continue;
      h5::Handle d = h5::open_dataset(g.id(), member);
      h5::set_rows(d.id(), keep);
    }
    return;
  }
  for (const std::string& m : h5::members(g.id())) truncate_elements(file, path + "/" + m, last);
}

std::string xml_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default: out += c;
    }
  }
  return out;
}

}  // namespace

struct H5mdWriter::Impl {
  struct Series {
    Element e;
    std::size_t width = 1;
    std::size_t chunk_rows = kSeriesChunk;
    std::vector<std::int64_t> steps;
    std::vector<double> times, values;
  };

  std::string path;
  // declared first, closed last
  h5::Handle file;
  std::size_t n = 0;  // grains per snapshot; 0 before the first
  Element position, velocity, spin;
  std::map<std::string, Series> series;
  // column names of series not created yet
  std::map<std::string, std::vector<std::string>> columns;
  std::vector<double> scratch;
  // Disk held past the file's end at each flush, twice the most the file grew between two
  // flushes, and a flush before the data appended since the last one reach a quarter of it:
  // so HDF5's writes land on disk already allocated, and a full disk stops the run at a flush,
  // with the file whole up to it.
  DiskReserve reserve;
  std::uint64_t held_bytes = kMinHeldBytes;
  std::uint64_t end_at_flush = 0;
  std::uint64_t appended_since_flush = 0;
  bool stopped = false;  // holding failed: nothing more is written

  std::uint64_t end_of_file() const {
    haddr_t end = 0;
    if (H5Fget_eoa(file.id(), &end) < 0) throw h5::Error("HDF5: the size of " + path + h5::cause());
    return end;
  }

  void flush_and_hold() {
    if (stopped) throw h5::Error(path + ": not written since holding disk space for it failed");
    for (auto& [name, s] : series) write_pending(s);
    if (H5Fflush(file.id(), H5F_SCOPE_GLOBAL) < 0) throw h5::Error("HDF5: flushing " + path + h5::cause());
    const std::uint64_t end = end_of_file();
    held_bytes = std::max(held_bytes, 2 * (end - std::min(end, end_at_flush)));
    end_at_flush = end;
    appended_since_flush = 0;
    try {
      reserve.hold(end, held_bytes);
    } catch (...) {
      stopped = true;
      throw;
    }
  }

  // counts data about to be appended, flushing first when they would outgrow what is held
  void will_append(std::uint64_t bytes) {
    if (stopped) throw h5::Error(path + ": not written since holding disk space for it failed");
    if (appended_since_flush + bytes > held_bytes / 4) {
      held_bytes = std::max(held_bytes, 4 * bytes + kMinHeldBytes);
      flush_and_hold();
    }
    appended_since_flush += bytes;
  }

  void write_pending(Series& s) {
    const std::size_t rows = s.steps.size();
    if (rows == 0) return;
    h5::append_rows(s.e.step.id(), H5T_NATIVE_INT64, s.steps.data(), rows);
    h5::append_rows(s.e.time.id(), H5T_NATIVE_DOUBLE, s.times.data(), rows);
    h5::append_rows(s.e.value.id(), H5T_NATIVE_DOUBLE, s.values.data(), rows);
    s.steps.clear();
    s.times.clear();
    s.values.clear();
  }

  void open_snapshots() {
    const std::string g = kGrains;
    if (!h5::exists(file.id(), g + "/position/value")) return;
    position = open_element(file.id(), g + "/position");
    velocity = open_element(file.id(), g + "/velocity");
    spin = open_element(file.id(), g + "/spin");
    const std::vector<hsize_t> dims = h5::extent(position.value.id());
    if (dims.size() != 3 || dims[2] != 3)
      throw h5::Error(path + ": " + g + "/position/value is not frames x N x 3");
    n = dims[1];
  }
};

H5mdWriter::H5mdWriter(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

H5mdWriter::H5mdWriter(const std::string& path, const H5mdMetadata& meta)
    : impl_(std::make_unique<Impl>()) {
  impl_->path = path;
  impl_->file = h5::create_file(path);
  const hid_t f = impl_->file.id();
  write_h5md_header(f, meta);
  {
    // H5MD requires a box per particles group; the container is not periodic, and for
    // boundary "none" the edges are optional (MDAnalysis then reports no dimensions)
    h5::Handle box = h5::require_group(f, std::string(kGrains) + "/box");
    h5::write_attribute(box.id(), "dimension", std::int64_t{3});
    h5::write_attribute(box.id(), "boundary", std::vector<std::string>{"none", "none", "none"});
  }
  impl_->reserve = DiskReserve(path);
  impl_->flush_and_hold();
}

void write_h5md_header(std::int64_t f, const H5mdMetadata& meta) {
  {
    h5::Handle h5md = h5::create_group(f, "h5md");
    h5::write_attribute(h5md.id(), "version", std::vector<std::int32_t>{1, 1});
    h5::Handle author = h5::create_group(h5md.id(), "author");
    h5::write_attribute(author.id(), "name", meta.author);
    h5::Handle creator = h5::create_group(h5md.id(), "creator");
    h5::write_attribute(creator.id(), "name", meta.creator);
    h5::write_attribute(creator.id(), "version", meta.creator_version);
  }
  {
    h5::Handle params = h5::create_group(f, "parameters");
    h5::write_attribute(params.id(), "scene_file", meta.scene_file);
    h5::write_attribute(params.id(), "scene_toml", meta.scene_toml);
    h5::write_attribute(params.id(), "engine_version", meta.creator_version);
    h5::write_attribute(params.id(), "duration_s", meta.duration_s);
    h5::write_attribute(params.id(), "command_line", meta.command_line);
    if (!meta.run_id.empty()) h5::write_attribute(params.id(), "run_id", meta.run_id);
  }
}

std::optional<std::string> output_run_id(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) return std::nullopt;
  try {
    h5::Handle f = h5::open_file_read(path);
    if (!h5::is_group(f.id(), "parameters")) return std::nullopt;
    h5::Handle params = h5::open_group(f.id(), "parameters");
    return h5::has_attribute(params.id(), "run_id") ? h5::read_string_attribute(params.id(), "run_id") : std::string();
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

std::unique_ptr<H5mdWriter> H5mdWriter::reopen(const std::string& path, const H5mdMetadata& meta,
                                               std::uint64_t resume_step) {
  auto impl = std::make_unique<Impl>();
  impl->path = path;
  impl->file = h5::open_file_rw(path);
  const hid_t f = impl->file.id();
  // A run killed at the end of a flush, before HDF5 rewrote its superblock, leaves metadata
  // past the end of allocation the superblock records: reading it fails, and closing would
  // cut the file back to that end, losing it for good. The allocation is first made to reach
  // the file's end (what `h5clear --increment` does).
  if (H5Fincrement_filesize(f, 0) < 0) throw std::runtime_error(path + ": cannot resume: HDF5 cannot extend its allocation");
  if (!h5::is_group(f, "parameters"))
    throw std::runtime_error(path + ": cannot resume: no /parameters group (not a vibrodem H5MD file)");
  {
    h5::Handle params = h5::open_group(f, "parameters");
    for (const char* key : {"scene_toml", "engine_version"})
      if (!h5::has_attribute(params.id(), key))
        throw std::runtime_error(path + ": cannot resume: /parameters has no attribute " + key);
    if (h5::read_string_attribute(params.id(), "scene_toml") != meta.scene_toml)
      throw std::runtime_error(path + ": cannot resume: written for another scene (/parameters scene_toml differs from " +
                               (meta.scene_file.empty() ? std::string("this run's scene") : meta.scene_file) + ")");
    const std::string version = h5::read_string_attribute(params.id(), "engine_version");
    if (version != meta.creator_version)
      throw std::runtime_error(path + ": cannot resume: written by engine version " + version +
                               ", this is " + meta.creator_version);
    const std::string run_id =
        h5::has_attribute(params.id(), "run_id") ? h5::read_string_attribute(params.id(), "run_id") : std::string();
    if (run_id != meta.run_id)  // "" on both sides: files from before runs had ids
      throw std::runtime_error(path + ": cannot resume: it holds another run (run id " + (run_id.empty() ? "none" : run_id) +
                               ") than the checkpoint's (" + (meta.run_id.empty() ? "none" : meta.run_id) +
                               "): the checkpoint was left by an earlier run of this output or of another sharing its "
                               "[checkpoint] file; start afresh (without --resume)");
  }
  const auto last = static_cast<std::int64_t>(resume_step);
  truncate_elements(f, "particles", last);
  truncate_elements(f, "observables", last);
  h5::remove(f, "results");
  impl->open_snapshots();
  impl->reserve = DiskReserve(path);
  impl->flush_and_hold();
  return std::unique_ptr<H5mdWriter>(new H5mdWriter(std::move(impl)));
}

H5mdWriter::~H5mdWriter() {
  if (!impl_ || impl_->stopped) return;
  // a destructor cannot report: what is lost here is what flush() would have thrown about
  try {
    for (auto& [name, s] : impl_->series) impl_->write_pending(s);
    impl_->reserve.release(impl_->end_of_file());  // the file ends where HDF5's data do
  } catch (...) {
  }
}

void H5mdWriter::append_snapshot(std::uint64_t step, double time_s, const GrainState& grains) {
  Impl& m = *impl_;
  const std::size_t n = grains.size();
  const hid_t f = m.file.id();
  const std::string g = kGrains;
  if (n == 0) throw h5::Error(m.path + ": a snapshot needs at least one grain");
  if (grains.slot_of_id.size() != n)
    throw h5::Error(m.path + ": snapshot: grain ids are not 0.." + std::to_string(n - 1));
  if (m.n == 0) {
    const hsize_t nn = n;
    m.position = create_element(f, g + "/position", {nn, 3}, kSnapshotIndexChunk, 1, "m");
    m.velocity = create_element(f, g + "/velocity", {nn, 3}, kSnapshotIndexChunk, 1, "m/s");
    m.spin = create_element(f, g + "/spin", {nn, 3}, kSnapshotIndexChunk, 1, "rad/s");
    m.n = n;
  } else if (m.n != n) {
    throw h5::Error(m.path + ": snapshot of " + std::to_string(n) + " grains, the file has " +
                    std::to_string(m.n));
  }
  // position, velocity and spin, and once radius, mass and material
  const bool first = !h5::exists(f, g + "/radius");
  m.will_append(n * 9 * sizeof(double) + (first ? n * 3 * sizeof(double) : 0));
  // constant per grain: H5MD time-independent elements, plain datasets
  if (first) {
    h5::Handle pg = h5::open_group(f, g);
    std::vector<double> radius(n), mass(n);
    std::vector<std::int64_t> material(n);
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint32_t s = grains.slot_of_id[i];
      radius[i] = grains.radius_m[s];
      mass[i] = grains.mass_kg[s];
      material[i] = grains.material[s];
    }
    h5::write_dataset(pg.id(), "radius", radius, n);
    h5::write_dataset(pg.id(), "mass", mass, n);
    h5::write_dataset(pg.id(), "material", material);
    h5::write_attribute(h5::open_dataset(pg.id(), "radius").id(), "unit_si", std::string("m"));
    h5::write_attribute(h5::open_dataset(pg.id(), "mass").id(), "unit_si", std::string("kg"));
  }
  const auto step_i = static_cast<std::int64_t>(step);
  auto write = [&](Element& e, const AlignedVector<double>& a, const AlignedVector<double>& b,
                   const AlignedVector<double>& c) {
    m.scratch.resize(3 * n);
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint32_t s = grains.slot_of_id[i];
      m.scratch[3 * i] = a[s];
      m.scratch[3 * i + 1] = b[s];
      m.scratch[3 * i + 2] = c[s];
    }
    h5::append_rows(e.value.id(), H5T_NATIVE_DOUBLE, m.scratch.data(), 1);
    h5::append_rows(e.step.id(), H5T_NATIVE_INT64, &step_i, 1);
    h5::append_rows(e.time.id(), H5T_NATIVE_DOUBLE, &time_s, 1);
  };
  write(m.position, grains.x, grains.y, grains.z);
  write(m.velocity, grains.vx, grains.vy, grains.vz);
  write(m.spin, grains.wx, grains.wy, grains.wz);
}

void H5mdWriter::append_series(const std::string& name, std::uint64_t step, double time_s,
                               const double* value, std::size_t width, const std::string& unit_si) {
  Impl& m = *impl_;
  if (width == 0) throw h5::Error(m.path + ": series " + name + " with width 0");
  auto it = m.series.find(name);
  if (it == m.series.end()) {
    Impl::Series s;
    s.width = width;
    s.chunk_rows = std::clamp<std::size_t>(kMaxChunkDoubles / width, 1, kSeriesChunk);
    const std::string path = "observables/" + name;
    if (h5::exists(m.file.id(), path + "/value")) {
      // a resumed run continues the series the interrupted one wrote
      s.e = open_element(m.file.id(), path);
      const std::vector<hsize_t> dims = h5::extent(s.e.value.id());
      const std::size_t had = dims.size() == 1 ? 1 : dims[1];
      if (had != width)
        throw h5::Error(m.path + ": series " + name + " has width " + std::to_string(had) +
                        " in the file, " + std::to_string(width) + " appended");
    } else {
      std::vector<hsize_t> inner;
      if (width > 1) inner.push_back(width);
      s.e = create_element(m.file.id(), path, inner, kSeriesChunk, s.chunk_rows, unit_si);
      if (auto c = m.columns.find(name); c != m.columns.end()) {
        if (c->second.size() != width)
          throw h5::Error(m.path + ": series " + name + ": " + std::to_string(c->second.size()) +
                          " column names for width " + std::to_string(width));
        h5::write_attribute(s.e.value.id(), "columns", c->second);
      }
    }
    it = m.series.emplace(name, std::move(s)).first;
  } else if (it->second.width != width) {
    throw h5::Error(m.path + ": series " + name + " has width " + std::to_string(it->second.width) +
                    ", " + std::to_string(width) + " appended");
  }
  Impl::Series& s = it->second;
  m.will_append((2 + width) * sizeof(double));
  s.steps.push_back(static_cast<std::int64_t>(step));
  s.times.push_back(time_s);
  s.values.insert(s.values.end(), value, value + width);
  if (s.steps.size() >= s.chunk_rows) m.write_pending(s);
}

void H5mdWriter::set_series_columns(const std::string& name, const std::vector<std::string>& columns) {
  Impl& m = *impl_;
  auto it = m.series.find(name);
  if (it == m.series.end()) {
    m.columns[name] = columns;
    return;
  }
  if (columns.size() != it->second.width)
    throw h5::Error(m.path + ": series " + name + ": " + std::to_string(columns.size()) +
                    " column names for width " + std::to_string(it->second.width));
  const hid_t value = it->second.e.value.id();
  if (h5::has_attribute(value, "columns")) H5Adelete(value, "columns");
  h5::write_attribute(value, "columns", columns);
}

void H5mdWriter::write_result(const std::string& group, const std::string& name,
                              const std::vector<double>& data, std::size_t rows, std::size_t cols,
                              const std::string& unit_si, const std::string& description) {
  Impl& m = *impl_;
  m.will_append(data.size() * sizeof(double));
  std::string full = "results/" + group + "/" + name;
  const std::size_t cut = full.rfind('/');
  h5::Handle parent = h5::require_group(m.file.id(), full.substr(0, cut));
  const std::string leaf = full.substr(cut + 1);
  h5::remove(parent.id(), leaf);
  h5::write_dataset(parent.id(), leaf, data, rows, cols);
  h5::Handle d = h5::open_dataset(parent.id(), leaf);
  h5::write_attribute(d.id(), "unit_si", unit_si);
  h5::write_attribute(d.id(), "description", description);
}

void H5mdWriter::flush() {
  impl_->flush_and_hold();
}

namespace {

// /xdmf/frame_K/NAME: an HDF5 virtual dataset (no data of its own) that is frame K of
// /particles/grains/NAME/value, (frames, n, 3)
void frame_view(hid_t file, const std::string& name, std::size_t frame, std::size_t frames, std::size_t n) {
  const std::string source = std::string("/") + kGrains + "/" + name + "/value";
  const std::string view = "xdmf/frame_" + std::to_string(frame);
  h5::Handle group = h5::require_group(file, view);
  const hsize_t view_dims[2] = {n, 3};
  const hsize_t source_dims[3] = {frames, n, 3};
  const hsize_t start[3] = {frame, 0, 0}, count[3] = {1, n, 3};
  h5::Handle view_space(H5Screate_simple(2, view_dims, nullptr), H5Sclose, "dataspace");
  h5::Handle source_space(H5Screate_simple(3, source_dims, nullptr), H5Sclose, "dataspace");
  if (H5Sselect_hyperslab(source_space.id(), H5S_SELECT_SET, start, nullptr, count, nullptr) < 0)
    throw h5::Error("HDF5: selecting frame " + std::to_string(frame) + " of " + source + h5::cause());
  h5::Handle dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose, "dataset properties");
  if (H5Pset_virtual(dcpl.id(), view_space.id(), ".", source.c_str(), source_space.id()) < 0)
    throw h5::Error("HDF5: mapping " + view + "/" + name + " onto " + source + h5::cause());
  h5::Handle set(H5Dcreate2(group.id(), name.c_str(), H5T_IEEE_F64LE, view_space.id(), H5P_DEFAULT, dcpl.id(),
                            H5P_DEFAULT),
                 H5Dclose, "creating " + view + "/" + name);
}

}  // namespace

std::string xdmf_companion(const std::string& h5md_path) {
  return std::filesystem::path(h5md_path).replace_extension(".xdmf").string();
}

std::string xdmf_views(const std::string& h5md_path, const std::string& xdmf_path, const std::string& named_h5md_path) {
  namespace fs = std::filesystem;
  h5::Handle file = h5::open_file_rw(h5md_path);
  const std::string g = kGrains;
  const bool has_snapshots = h5::exists(file.id(), g + "/position/value");
  if (!has_snapshots && !h5::exists(file.id(), "state/position_m"))
    throw h5::Error(h5md_path + ": neither snapshots (/" + g + "/position/value) nor a /state to describe");

  // datasets are named relative to the XDMF file, so the pair can be moved together
  fs::path h5_rel = fs::absolute(named_h5md_path);
  const fs::path rel = h5_rel.lexically_relative(fs::absolute(xdmf_path).parent_path());
  if (!rel.empty()) h5_rel = rel;
  const std::string h5_name = xml_escape(h5_rel.string());

  std::ostringstream x;
  x.precision(17);
  std::string n_text;
  auto item = [&](const std::string& dataset, bool vector) {
    x << "        <DataItem Dimensions=\"" << n_text << (vector ? " 3" : "")
      << "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" << h5_name << ":/" << dataset << "</DataItem>\n";
  };
  auto grid = [&](const std::string& name, double time_s, const std::string& position, const std::string& radius,
                  const std::string& velocity) {
    x << "    <Grid Name=\"" << name << "\" GridType=\"Uniform\">\n"
      << "      <Time Value=\"" << time_s << "\"/>\n"
      << "      <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << n_text << "\" NodesPerElement=\"1\"/>\n"
      << "      <Geometry GeometryType=\"XYZ\">\n";
    item(position, true);
    x << "      </Geometry>\n";
    if (!radius.empty()) {
      x << "      <Attribute Name=\"radius_m\" AttributeType=\"Scalar\" Center=\"Node\">\n";
      item(radius, false);
      x << "      </Attribute>\n";
    }
    if (!velocity.empty()) {
      x << "      <Attribute Name=\"velocity_m_s\" AttributeType=\"Vector\" Center=\"Node\">\n";
      item(velocity, true);
      x << "      </Attribute>\n";
    }
    x << "    </Grid>\n";
  };
  x << "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n  <Domain>\n";
  if (has_snapshots) {
    std::vector<std::size_t> tdims;
    const std::vector<double> times = h5::read_dataset(file.id(), g + "/position/time", tdims);
    const std::vector<hsize_t> dims = h5::extent(h5::open_dataset(file.id(), g + "/position/value").id());
    const std::size_t frames = std::min<std::size_t>(dims[0], times.size());
    n_text = std::to_string(dims[1]);
    const bool has_velocity = h5::exists(file.id(), g + "/velocity/value") &&
                              h5::extent(h5::open_dataset(file.id(), g + "/velocity/value").id())[0] >= frames;
    const std::string radius = h5::exists(file.id(), g + "/radius") ? g + "/radius" : "";
    h5::remove(file.id(), "xdmf");
    {
      h5::Handle views = h5::create_group(file.id(), "xdmf");
      h5::write_attribute(views.id(), "description",
                          std::string("frame_K/{position,velocity}: frame K of /particles/grains/*/value as an HDF5 "
                                      "virtual dataset (no data of its own), for XDMF readers that cannot slice"));
    }
    for (std::size_t k = 0; k < frames; ++k) {
      frame_view(file.id(), "position", k, dims[0], dims[1]);
      if (has_velocity) frame_view(file.id(), "velocity", k, dims[0], dims[1]);
    }
    x << "    <Grid Name=\"grains\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
    for (std::size_t k = 0; k < frames; ++k) {
      const std::string frame = "xdmf/frame_" + std::to_string(k) + "/";
      grid("snapshot_" + std::to_string(k), times[k], frame + "position", radius,
           has_velocity ? frame + "velocity" : "");
    }
    x << "    </Grid>\n";
  } else {
    h5::Handle state = h5::open_group(file.id(), "state");
    n_text = std::to_string(h5::extent(h5::open_dataset(state.id(), "position_m").id())[0]);
    grid("state", h5::read_double_attribute(state.id(), "time_s"), "state/position_m", "state/radius_m",
         "state/velocity_m_s");
  }
  x << "  </Domain>\n</Xdmf>\n";
  file.close();
  return x.str();
}

void write_xdmf(const std::string& h5md_path, const std::string& xdmf_path, const std::string& named_h5md_path) {
  const std::string text = xdmf_views(h5md_path, xdmf_path, named_h5md_path);
  const std::string part = xdmf_path + ".part";
  std::ofstream out(part);
  out << text;
  out.close();
  if (!out) throw h5::Error("writing " + part + " failed");
  std::filesystem::rename(part, xdmf_path);
}

}  // namespace vd
