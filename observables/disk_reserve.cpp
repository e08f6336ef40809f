#include "observables/disk_reserve.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <utility>

#include "observables/h5.hpp"

namespace vd {

DiskReserve::DiskReserve(const std::string& path) : path_(path) {
  fd_ = ::open(path.c_str(), O_WRONLY | O_CLOEXEC);
  if (fd_ < 0) throw h5::Error(path + ": cannot open it to hold disk space for it: " + std::strerror(errno));
}

DiskReserve::~DiskReserve() {
  if (fd_ >= 0) ::close(fd_);
}

DiskReserve::DiskReserve(DiskReserve&& o) noexcept : path_(std::move(o.path_)), fd_(o.fd_) { o.fd_ = -1; }

DiskReserve& DiskReserve::operator=(DiskReserve&& o) noexcept {
  if (this != &o) {
    if (fd_ >= 0) ::close(fd_);
    path_ = std::move(o.path_);
    fd_ = o.fd_;
    o.fd_ = -1;
  }
  return *this;
}

void DiskReserve::hold(std::uint64_t from_byte, std::uint64_t bytes) {
  if (fd_ < 0) return;
  const int err = ::posix_fallocate(fd_, static_cast<off_t>(from_byte), static_cast<off_t>(bytes));
  if (err != 0)
    throw h5::Error(path_ + ": cannot hold " + std::to_string(bytes >> 20) + " MiB of disk ahead of its end: " +
                    std::strerror(err));
}

void DiskReserve::hold_past_end(const std::string& path, std::uint64_t bytes) {
  std::error_code ec;
  const std::uint64_t end = std::filesystem::file_size(path, ec);
  if (ec) throw h5::Error(path + ": cannot hold disk space for it: " + ec.message());
  DiskReserve(path).hold(end, bytes);
}

void DiskReserve::release(std::uint64_t end_byte) {
  if (fd_ < 0) return;
  if (::ftruncate(fd_, static_cast<off_t>(end_byte)) != 0)
    throw h5::Error(path_ + ": cannot give back the disk held past its end: " + std::strerror(errno));
}

}  // namespace vd
