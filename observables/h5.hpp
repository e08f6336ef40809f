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

 private:
  hid_t id_ = -1;
  herr_t (*close_)(hid_t) = nullptr;
};

Handle create_file(const std::string& path);  // truncates
Handle open_file_read(const std::string& path);
Handle create_group(hid_t parent, const std::string& name);
Handle open_group(hid_t parent, const std::string& name);
bool exists(hid_t parent, const std::string& path);

void write_attribute(hid_t obj, const std::string& name, const std::string& value);
void write_attribute(hid_t obj, const std::string& name, double value);
void write_attribute(hid_t obj, const std::string& name, std::int64_t value);
void write_attribute(hid_t obj, const std::string& name, const std::vector<std::int32_t>& value);
std::string read_string_attribute(hid_t obj, const std::string& name);
double read_double_attribute(hid_t obj, const std::string& name);

// row-major rows x cols
void write_dataset(hid_t parent, const std::string& name, const std::vector<double>& data,
                   std::size_t rows, std::size_t cols = 1);
void write_dataset(hid_t parent, const std::string& name, const std::vector<std::int64_t>& data);
// reads a whole dataset; rows and cols out
std::vector<double> read_dataset(hid_t parent, const std::string& name, std::size_t& rows,
                                 std::size_t& cols);

}  // namespace vd::h5
