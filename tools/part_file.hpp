// A file written under a temporary name (PATH.part) and renamed when whole: this guard
// removes it when the writing stops half-way (an exception), so that nothing half-written is
// left behind, and no stale .part fills a disk.
#pragma once

#include <filesystem>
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

}  // namespace vd
