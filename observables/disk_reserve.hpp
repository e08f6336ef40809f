// Disk space held on disk ahead of a file that HDF5 grows, so that a full disk (or a file-size
// limit) is met when the space is asked for, between two flushes, and never in the middle of
// HDF5's own writes: a write that fails there leaves a file no reader can open.
#pragma once

#include <cstdint>
#include <string>

namespace vd {

class DiskReserve {
 public:
  DiskReserve() = default;
  // opens a descriptor of its own on an existing file
  explicit DiskReserve(const std::string& path);
  ~DiskReserve();
  DiskReserve(DiskReserve&& o) noexcept;
  DiskReserve& operator=(DiskReserve&& o) noexcept;
  DiskReserve(const DiskReserve&) = delete;
  DiskReserve& operator=(const DiskReserve&) = delete;

  // allocates bytes [from_byte, from_byte + bytes) of the file on disk (the file's size grows
  // to their end if it is shorter); throws h5::Error naming the file and the system's cause
  void hold(std::uint64_t from_byte, std::uint64_t bytes);
  // cuts the file back to end_byte: gives back what is held past it
  void release(std::uint64_t end_byte);
  // holds `bytes` past the file's present end, for writes of a closed HDF5 file reopened
  // (HDF5 allocates from the end; its close cuts the file back to what it used)
  static void hold_past_end(const std::string& path, std::uint64_t bytes);

 private:
  std::string path_;
  int fd_ = -1;
};

}  // namespace vd
