// Thin RAII wrappers over the HDF5 C API, for the few shapes vibrodem writes and reads.
#pragma once

#include <hdf5.h>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace vd::h5 {

struct Error : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// owns one hid_t, closed with the matching H5*close
class Handle {
 public:
  Handle() = default;
  Handle(hid_t id, herr_t (*close)(hid_t), const std::string& what);
  Handle(Handle&& o) noexcept : id_(o.id_), close_(o.close_) { o.id_ = -1; }
  Handle& operator=(Handle&& o) noexcept;
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle();
  hid_t id() const { return id_; }
  // closes now and throws if HDF5 reports a failure: a file's data reach the disk at its
  // close, so a file that must be whole (a filled bed, a checkpoint) is closed this way
  void close();

 private:
  hid_t id_ = -1;
  herr_t (*close_)(hid_t) = nullptr;
};

// the innermost cause on HDF5's error stack (": No space left on device"), or ""; clears it
std::string cause();

Handle create_file(const std::string& path);  // truncates
// the same in HDF5 1.10's format (smaller object headers, no index for a one-chunk dataset:
// a third of a summary's bytes); HDF5 1.8 cannot read it
Handle create_file_v110(const std::string& path);
Handle open_file_read(const std::string& path);
Handle open_file_rw(const std::string& path);
Handle create_group(hid_t parent, const std::string& name);
Handle open_group(hid_t parent, const std::string& name);
// opens the group at a slash-separated path, creating it and any missing intermediates
Handle require_group(hid_t parent, const std::string& path);
bool exists(hid_t parent, const std::string& path);
bool is_group(hid_t parent, const std::string& path);
// names of a group's direct members, in name order
std::vector<std::string> members(hid_t group);
// removes a link (a dataset or a whole group) if it exists
void remove(hid_t parent, const std::string& path);
// copies an object (a dataset or a whole group, with its attributes) into another file or group
void copy(hid_t from, const std::string& path, hid_t to, const std::string& name);

void write_attribute(hid_t obj, const std::string& name, const std::string& value);
void write_attribute(hid_t obj, const std::string& name, double value);
void write_attribute(hid_t obj, const std::string& name, std::int64_t value);
void write_attribute(hid_t obj, const std::string& name, const std::vector<std::int32_t>& value);
// a 1-D array of fixed-length strings (H5MD's box boundary)
void write_attribute(hid_t obj, const std::string& name, const std::vector<std::string>& value);
bool has_attribute(hid_t obj, const std::string& name);
std::string read_string_attribute(hid_t obj, const std::string& name);
std::vector<std::string> read_string_array_attribute(hid_t obj, const std::string& name);
double read_double_attribute(hid_t obj, const std::string& name);
std::int64_t read_int64_attribute(hid_t obj, const std::string& name);
std::vector<std::int32_t> read_int32_array_attribute(hid_t obj, const std::string& name);

// row-major rows x cols
void write_dataset(hid_t parent, const std::string& name, const std::vector<double>& data,
                   std::size_t rows, std::size_t cols = 1);
void write_dataset(hid_t parent, const std::string& name, const std::vector<std::int64_t>& data);
// reads a whole dataset; rows and cols out
std::vector<double> read_dataset(hid_t parent, const std::string& name, std::size_t& rows,
                                 std::size_t& cols);
// reads a whole dataset of any rank, converted to double; its dimensions out
std::vector<double> read_dataset(hid_t parent, const std::string& name, std::vector<std::size_t>& dims);
std::vector<std::int64_t> read_int64_dataset(hid_t parent, const std::string& name);

// Extensible datasets: the first dimension grows without limit, the others are `inner`
// (empty for 1-D); chunks hold `chunk_rows` rows.
Handle open_dataset(hid_t parent, const std::string& name);
Handle create_extensible(hid_t parent, const std::string& name, hid_t type,
                         const std::vector<hsize_t>& inner, hsize_t chunk_rows);
// the dataset's dimensions
std::vector<hsize_t> extent(hid_t dataset);
// appends `rows` rows of the dataset's inner shape from `data` (memory type `mem_type`)
void append_rows(hid_t dataset, hid_t mem_type, const void* data, std::size_t rows);
// shrinks (or grows) the first dimension to `rows`
void set_rows(hid_t dataset, std::size_t rows);

}  // namespace vd::h5
