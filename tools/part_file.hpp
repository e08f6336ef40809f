// A file written under a temporary name (PATH.part) and renamed when whole: this guard
// removes it when the writing stops half-way (an exception), so that nothing half-written is
// left behind, and no stale .part fills a disk.
#pragma once

#include <fmt/format.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <system_error>

namespace vd {

class PartFile {
 public:
  explicit PartFile(std::string path) : path_(std::move(path)) {}
  ~PartFile() {
    std::error_code ec;
    if (!kept_) std::filesystem::remove(path_, ec);
  }
  PartFile(const PartFile&) = delete;
  PartFile& operator=(const PartFile&) = delete;

  const std::string& path() const { return path_; }
  // renames it to FINAL_PATH (atomic on one file system): the writing is done
  void rename_to(const std::string& final_path) {
    std::filesystem::rename(path_, final_path);
    kept_ = true;
  }

 private:
  std::string path_;
  bool kept_ = false;
};

// Writes PATH.part, then renames it to PATH: a file that exists is whole. Throws
// std::runtime_error naming the file when it cannot be written (a full disk).
inline void write_atomic(const std::string& path, const std::string& text) {
  PartFile part(path + ".part");
  {
    std::ofstream out(part.path(), std::ios::binary | std::ios::trunc);
    if (!out.is_open())  // a read-only or missing directory, not a full disk
      throw std::runtime_error(fmt::format("{}: cannot create the file ({})", path, std::strerror(errno)));
    out << text;
    if (!out.flush()) throw std::runtime_error(fmt::format("{}: cannot write the file (is the disk full?)", path));
  }
  part.rename_to(path);
}

}  // namespace vd
