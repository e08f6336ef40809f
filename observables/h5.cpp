#include "observables/h5.hpp"

namespace vd::h5 {

namespace {
// HDF5 prints its own error stack to stderr by default; the library reports through
// exceptions instead
struct SilenceAutoPrint {
  SilenceAutoPrint() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }
} silence;

Handle string_type(std::size_t n) {
  Handle t(H5Tcopy(H5T_C_S1), H5Tclose, "string type");
  H5Tset_size(t.id(), n == 0 ? 1 : n);
  H5Tset_cset(t.id(), H5T_CSET_UTF8);
  return t;
}
}  // namespace

Handle::Handle(hid_t id, herr_t (*close)(hid_t), const std::string& what) : id_(id), close_(close) {
  if (id_ < 0) throw Error("HDF5: " + what + " failed");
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

Handle create_file(const std::string& path) {
  return Handle(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose,
                "creating file " + path);
}
Handle open_file_read(const std::string& path) {
  return Handle(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose, "opening " + path);
}
Handle create_group(hid_t parent, const std::string& name) {
  return Handle(H5Gcreate2(parent, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
                "creating group " + name);
}
Handle open_group(hid_t parent, const std::string& name) {
  return Handle(H5Gopen2(parent, name.c_str(), H5P_DEFAULT), H5Gclose, "opening group " + name);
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

}  // namespace vd::h5
