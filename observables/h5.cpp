#include "observables/h5.hpp"

#include <algorithm>

namespace vd::h5 {

namespace {
// HDF5 prints its own error stack to stderr by default; the library reports through
// exceptions instead
// Nor does it tear itself down at exit: after a failed write (a full disk) its exit handler
// retries the closes and crashes; every file is closed by its Handle before then anyway.
struct SilenceAutoPrint {
  SilenceAutoPrint() {
    H5dont_atexit();
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
} silence;

Handle string_type(std::size_t n) {
  Handle t(H5Tcopy(H5T_C_S1), H5Tclose, "string type");
  H5Tset_size(t.id(), n == 0 ? 1 : n);
  H5Tset_cset(t.id(), H5T_CSET_UTF8);
  return t;
}
}  // namespace

// the innermost description on HDF5's error stack: the cause ("No such file or directory",
// "file signature not found", "No space left on device")
std::string cause() {
  std::string innermost;
  H5Ewalk2(
      H5E_DEFAULT, H5E_WALK_DOWNWARD,
      [](unsigned, const H5E_error2_t* e, void* out) -> herr_t {
        if (e && e->desc && *e->desc) *static_cast<std::string*>(out) = e->desc;
        return 0;
      },
      &innermost);
  H5Eclear2(H5E_DEFAULT);
  // a system call's failure reads "... errno = 28, error message = 'No space left on device', ...": keep its message
  const auto m = innermost.find("error message = '");
  if (m != std::string::npos) {
    const auto b = m + 17, e = innermost.find('\'', b);
    innermost = innermost.substr(b, e == std::string::npos ? std::string::npos : e - b);
  }
  std::replace(innermost.begin(), innermost.end(), '\n', ' ');
  return innermost.empty() ? "" : ": " + innermost;
}

Handle::Handle(hid_t id, herr_t (*close)(hid_t), const std::string& what) : id_(id), close_(close) {
  if (id_ < 0) throw Error("HDF5: " + what + " failed" + cause());
}
void Handle::close() {
  if (id_ < 0) return;
  const hid_t id = id_;
  id_ = -1;
  if (close_(id) < 0) throw Error("HDF5: closing failed (the data may not be on disk)" + cause());
}
Handle& Handle::operator=(Handle&& o) noexcept {
  if (this != &o) {
    if (id_ >= 0) close_(id_);
    id_ = o.id_;
    close_ = o.close_;
    o.id_ = -1;
  }
  return *this;
}
Handle::~Handle() {
  if (id_ >= 0) close_(id_);
}

namespace {
// A small chunk cache per dataset: the output appends to ~30 extensible datasets in full
// chunks, so HDF5's default 1 MiB cache each only grows the run's memory with its length.
Handle file_access() {
  Handle fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose, "file access list");
  H5Pset_cache(fapl.id(), 0, 521, 64 * 1024, 0.75);
  // no file lock: a reader (h5py, MDAnalysis) may open the output while the run writes it,
  // up to its last flush, without locking=False; concurrent writers are refused by the
  // runner's own OUT.lock instead
  H5Pset_file_locking(fapl.id(), false, true);
  return fapl;
}
}  // namespace

Handle create_file(const std::string& path) {
  const Handle fapl = file_access();
  return Handle(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.id()), H5Fclose,
                "creating file " + path);
}
Handle create_file_v110(const std::string& path) {
  const Handle fapl = file_access();
  if (H5Pset_libver_bounds(fapl.id(), H5F_LIBVER_V110, H5F_LIBVER_LATEST) < 0)
    throw Error("HDF5: the 1.10 file format" + cause());
  return Handle(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.id()), H5Fclose, "creating file " + path);
}
Handle open_file_read(const std::string& path) {
  const Handle fapl = file_access();  // as the writer's: HDF5 refuses a file open twice with different locking
  return Handle(H5Fopen(path.c_str(), H5F_ACC_RDONLY, fapl.id()), H5Fclose, "opening " + path);
}
Handle open_file_rw(const std::string& path) {
  const Handle fapl = file_access();
  return Handle(H5Fopen(path.c_str(), H5F_ACC_RDWR, fapl.id()), H5Fclose, "opening " + path + " read-write");
}
Handle create_group(hid_t parent, const std::string& name) {
  return Handle(H5Gcreate2(parent, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
                "creating group " + name);
}
Handle open_group(hid_t parent, const std::string& name) {
  return Handle(H5Gopen2(parent, name.c_str(), H5P_DEFAULT), H5Gclose, "opening group " + name);
}
Handle require_group(hid_t parent, const std::string& path) {
  if (exists(parent, path)) return open_group(parent, path);
  Handle lcpl(H5Pcreate(H5P_LINK_CREATE), H5Pclose, "link property list");
  H5Pset_create_intermediate_group(lcpl.id(), 1);
  return Handle(H5Gcreate2(parent, path.c_str(), lcpl.id(), H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
                "creating group " + path);
}
bool exists(hid_t parent, const std::string& path) {
  // each component must exist for H5Lexists to be safe on the next one
  std::size_t pos = 0;
  while (pos != std::string::npos) {
    pos = path.find('/', pos + 1);
    if (H5Lexists(parent, path.substr(0, pos).c_str(), H5P_DEFAULT) <= 0) return false;
  }
  return true;
}

bool is_group(hid_t parent, const std::string& path) {
  if (!exists(parent, path)) return false;
  // H5Oget_info's signature changed between 1.10 and 1.12; the identifier type did not
  Handle obj(H5Oopen(parent, path.c_str(), H5P_DEFAULT), H5Oclose, "opening " + path);
  return H5Iget_type(obj.id()) == H5I_GROUP;
}
std::vector<std::string> members(hid_t group) {
  std::vector<std::string> out;
  auto collect = [](hid_t, const char* name, const H5L_info_t*, void* data) -> herr_t {
    static_cast<std::vector<std::string>*>(data)->emplace_back(name);
    return 0;
  };
  if (H5Literate(group, H5_INDEX_NAME, H5_ITER_INC, nullptr, collect, &out) < 0)
    throw Error("HDF5: listing a group" + cause());
  return out;
}
void remove(hid_t parent, const std::string& path) {
  if (exists(parent, path) && H5Ldelete(parent, path.c_str(), H5P_DEFAULT) < 0)
    throw Error("HDF5: removing " + path);
}

void copy(hid_t from, const std::string& path, hid_t to, const std::string& name) {
  if (H5Ocopy(from, path.c_str(), to, name.c_str(), H5P_DEFAULT, H5P_DEFAULT) < 0) throw Error("HDF5: copying " + path);
}

void write_attribute(hid_t obj, const std::string& name, const std::string& value) {
  Handle type = string_type(value.size());
  Handle space(H5Screate(H5S_SCALAR), H5Sclose, "scalar space");
  Handle attr(H5Acreate2(obj, name.c_str(), type.id(), space.id(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
              "creating attribute " + name);
  if (H5Awrite(attr.id(), type.id(), value.empty() ? "" : value.data()) < 0) throw Error("HDF5: writing attribute " + name);
}
void write_attribute(hid_t obj, const std::string& name, double value) {
  Handle space(H5Screate(H5S_SCALAR), H5Sclose, "scalar space");
  Handle attr(H5Acreate2(obj, name.c_str(), H5T_NATIVE_DOUBLE, space.id(), H5P_DEFAULT, H5P_DEFAULT),
              H5Aclose, "creating attribute " + name);
  if (H5Awrite(attr.id(), H5T_NATIVE_DOUBLE, &value) < 0) throw Error("HDF5: writing attribute " + name);
}
void write_attribute(hid_t obj, const std::string& name, std::int64_t value) {
  Handle space(H5Screate(H5S_SCALAR), H5Sclose, "scalar space");
  Handle attr(H5Acreate2(obj, name.c_str(), H5T_NATIVE_INT64, space.id(), H5P_DEFAULT, H5P_DEFAULT),
              H5Aclose, "creating attribute " + name);
  if (H5Awrite(attr.id(), H5T_NATIVE_INT64, &value) < 0) throw Error("HDF5: writing attribute " + name);
}
void write_attribute(hid_t obj, const std::string& name, const std::vector<std::int32_t>& value) {
  const hsize_t n = value.size();
  Handle space(H5Screate_simple(1, &n, nullptr), H5Sclose, "space");
  Handle attr(H5Acreate2(obj, name.c_str(), H5T_NATIVE_INT32, space.id(), H5P_DEFAULT, H5P_DEFAULT),
              H5Aclose, "creating attribute " + name);
  if (H5Awrite(attr.id(), H5T_NATIVE_INT32, value.data()) < 0) throw Error("HDF5: writing attribute " + name);
}

void write_attribute(hid_t obj, const std::string& name, const std::vector<std::string>& value) {
  std::size_t width = 1;
  for (const auto& v : value) width = std::max(width, v.size());
  std::string packed(width * value.size(), '\0');
  for (std::size_t i = 0; i < value.size(); ++i) packed.replace(i * width, value[i].size(), value[i]);
  Handle type = string_type(width);
  // strings shorter than the width are padded with NULs, which readers strip
  H5Tset_strpad(type.id(), H5T_STR_NULLPAD);
  const hsize_t n = value.size();
  Handle space(H5Screate_simple(1, &n, nullptr), H5Sclose, "space");
  Handle attr(H5Acreate2(obj, name.c_str(), type.id(), space.id(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
              "creating attribute " + name);
  if (H5Awrite(attr.id(), type.id(), packed.data()) < 0) throw Error("HDF5: writing attribute " + name);
}
bool has_attribute(hid_t obj, const std::string& name) { return H5Aexists(obj, name.c_str()) > 0; }

std::string read_string_attribute(hid_t obj, const std::string& name) {
  Handle attr(H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Aclose, "opening attribute " + name);
  Handle type(H5Aget_type(attr.id()), H5Tclose, "attribute type");
  if (H5Tget_class(type.id()) != H5T_STRING) throw Error("HDF5: attribute " + name + " is not a string");
  std::string out(H5Tget_size(type.id()), '\0');
  Handle mem = string_type(out.size());
  if (H5Aread(attr.id(), mem.id(), out.data()) < 0) throw Error("HDF5: reading attribute " + name);
  while (!out.empty() && out.back() == '\0') out.pop_back();
  return out;
}
std::vector<std::string> read_string_array_attribute(hid_t obj, const std::string& name) {
  Handle attr(H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Aclose, "opening attribute " + name);
  Handle type(H5Aget_type(attr.id()), H5Tclose, "attribute type");
  if (H5Tget_class(type.id()) != H5T_STRING || H5Tis_variable_str(type.id()) > 0)
    throw Error("HDF5: attribute " + name + " is not an array of fixed-length strings");
  Handle space(H5Aget_space(attr.id()), H5Sclose, "attribute space");
  const auto n = static_cast<std::size_t>(H5Sget_simple_extent_npoints(space.id()));
  const std::size_t width = H5Tget_size(type.id());
  std::string packed(n * width, '\0');
  if (H5Aread(attr.id(), type.id(), packed.data()) < 0) throw Error("HDF5: reading attribute " + name);
  std::vector<std::string> out;
  for (std::size_t i = 0; i < n; ++i) {
    std::string v = packed.substr(i * width, width);
    while (!v.empty() && (v.back() == '\0' || v.back() == ' ')) v.pop_back();
    out.push_back(v);
  }
  return out;
}
std::int64_t read_int64_attribute(hid_t obj, const std::string& name) {
  Handle attr(H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Aclose, "opening attribute " + name);
  std::int64_t v = 0;
  if (H5Aread(attr.id(), H5T_NATIVE_INT64, &v) < 0) throw Error("HDF5: reading attribute " + name);
  return v;
}
std::vector<std::int32_t> read_int32_array_attribute(hid_t obj, const std::string& name) {
  Handle attr(H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Aclose, "opening attribute " + name);
  Handle space(H5Aget_space(attr.id()), H5Sclose, "attribute space");
  std::vector<std::int32_t> out(static_cast<std::size_t>(H5Sget_simple_extent_npoints(space.id())));
  if (H5Aread(attr.id(), H5T_NATIVE_INT32, out.data()) < 0) throw Error("HDF5: reading attribute " + name);
  return out;
}
double read_double_attribute(hid_t obj, const std::string& name) {
  Handle attr(H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Aclose, "opening attribute " + name);
  double v = 0;
  if (H5Aread(attr.id(), H5T_NATIVE_DOUBLE, &v) < 0) throw Error("HDF5: reading attribute " + name);
  return v;
}

void write_dataset(hid_t parent, const std::string& name, const std::vector<double>& data,
                   std::size_t rows, std::size_t cols) {
  if (data.size() != rows * cols) throw Error("HDF5: dataset " + name + " has the wrong size");
  const hsize_t dims[2] = {rows, cols};
  Handle space(H5Screate_simple(cols == 1 ? 1 : 2, dims, nullptr), H5Sclose, "space");
  Handle set(H5Dcreate2(parent, name.c_str(), H5T_NATIVE_DOUBLE, space.id(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
             H5Dclose, "creating dataset " + name);
  if (H5Dwrite(set.id(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()) < 0)
    throw Error("HDF5: writing dataset " + name);
}
void write_dataset(hid_t parent, const std::string& name, const std::vector<std::int64_t>& data) {
  const hsize_t n = data.size();
  Handle space(H5Screate_simple(1, &n, nullptr), H5Sclose, "space");
  Handle set(H5Dcreate2(parent, name.c_str(), H5T_NATIVE_INT64, space.id(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
             H5Dclose, "creating dataset " + name);
  if (H5Dwrite(set.id(), H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()) < 0)
    throw Error("HDF5: writing dataset " + name);
}

std::vector<double> read_dataset(hid_t parent, const std::string& name, std::size_t& rows, std::size_t& cols) {
  Handle set(H5Dopen2(parent, name.c_str(), H5P_DEFAULT), H5Dclose, "opening dataset " + name);
  Handle space(H5Dget_space(set.id()), H5Sclose, "dataset space");
  const int rank = H5Sget_simple_extent_ndims(space.id());
  if (rank < 1 || rank > 2) throw Error("HDF5: dataset " + name + " must be 1- or 2-dimensional");
  hsize_t dims[2] = {1, 1};
  H5Sget_simple_extent_dims(space.id(), dims, nullptr);
  rows = dims[0];
  cols = rank == 2 ? dims[1] : 1;
  std::vector<double> out(rows * cols);
  if (H5Dread(set.id(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
    throw Error("HDF5: reading dataset " + name);
  return out;
}

std::vector<double> read_dataset(hid_t parent, const std::string& name, std::vector<std::size_t>& dims) {
  Handle set = open_dataset(parent, name);
  dims.clear();
  std::size_t n = 1;
  for (hsize_t d : extent(set.id())) {
    dims.push_back(d);
    n *= d;
  }
  std::vector<double> out(n);
  if (n > 0 && H5Dread(set.id(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
    throw Error("HDF5: reading dataset " + name);
  return out;
}
std::vector<std::int64_t> read_int64_dataset(hid_t parent, const std::string& name) {
  Handle set = open_dataset(parent, name);
  std::size_t n = 1;
  for (hsize_t d : extent(set.id())) n *= d;
  std::vector<std::int64_t> out(n);
  if (n > 0 && H5Dread(set.id(), H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
    throw Error("HDF5: reading dataset " + name);
  return out;
}

Handle open_dataset(hid_t parent, const std::string& name) {
  return Handle(H5Dopen2(parent, name.c_str(), H5P_DEFAULT), H5Dclose, "opening dataset " + name);
}
Handle create_extensible(hid_t parent, const std::string& name, hid_t type,
                         const std::vector<hsize_t>& inner, hsize_t chunk_rows) {
  std::vector<hsize_t> dims{0}, maxdims{H5S_UNLIMITED}, chunk{chunk_rows == 0 ? 1 : chunk_rows};
  for (hsize_t d : inner) {
    if (d == 0) throw Error("HDF5: dataset " + name + " would have an empty inner dimension");
    dims.push_back(d);
    maxdims.push_back(d);
    chunk.push_back(d);
  }
  const int rank = static_cast<int>(dims.size());
  Handle space(H5Screate_simple(rank, dims.data(), maxdims.data()), H5Sclose, "space");
  Handle dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose, "dataset property list");
  if (H5Pset_chunk(dcpl.id(), rank, chunk.data()) < 0) throw Error("HDF5: chunking " + name);
  return Handle(H5Dcreate2(parent, name.c_str(), type, space.id(), H5P_DEFAULT, dcpl.id(), H5P_DEFAULT),
                H5Dclose, "creating dataset " + name);
}
std::vector<hsize_t> extent(hid_t dataset) {
  Handle space(H5Dget_space(dataset), H5Sclose, "dataset space");
  const int rank = H5Sget_simple_extent_ndims(space.id());
  if (rank < 0) throw Error("HDF5: dataset rank");
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  H5Sget_simple_extent_dims(space.id(), dims.data(), nullptr);
  return dims;
}
void append_rows(hid_t dataset, hid_t mem_type, const void* data, std::size_t rows) {
  if (rows == 0) return;
  std::vector<hsize_t> dims = extent(dataset);
  if (dims.empty()) throw Error("HDF5: appending to a scalar dataset");
  std::vector<hsize_t> start(dims.size(), 0), count = dims;
  start[0] = dims[0];
  count[0] = rows;
  dims[0] += rows;
  if (H5Dset_extent(dataset, dims.data()) < 0) throw Error("HDF5: extending a dataset" + cause());
  Handle file_space(H5Dget_space(dataset), H5Sclose, "dataset space");
  H5Sselect_hyperslab(file_space.id(), H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr);
  Handle mem_space(H5Screate_simple(static_cast<int>(count.size()), count.data(), nullptr), H5Sclose,
                   "memory space");
  if (H5Dwrite(dataset, mem_type, mem_space.id(), file_space.id(), H5P_DEFAULT, data) < 0)
    throw Error("HDF5: appending to a dataset" + cause());
}
void set_rows(hid_t dataset, std::size_t rows) {
  std::vector<hsize_t> dims = extent(dataset);
  if (dims.empty()) throw Error("HDF5: resizing a scalar dataset");
  dims[0] = rows;
  if (H5Dset_extent(dataset, dims.data()) < 0) throw Error("HDF5: resizing a dataset" + cause());
}

}  // namespace vd::h5
