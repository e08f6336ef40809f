// Output in H5MD 1.1 (https://www.nongnu.org/h5md/h5md.html), written while the run goes.
//
// Layout: /h5md (version, author, creator), /parameters (the scene and engine version as
// attributes), /particles/grains/{position,velocity,spin,...}/{step,time,value} for snapshots
// at a low cadence, /observables/NAME/{step,time,value} for time series, and /results/... for
// what is not a time series (msd with its lags, spectra, distributions). Every dataset that
// grows is chunked and extensible; flush() makes everything appended so far readable, so a
// killed run leaves a file valid up to its last flush. Units are SI and recorded in a
// `unit_si` attribute (MDAnalysis rejects a `unit` attribute it does not know, such as "m").
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "kernel/grains.hpp"

namespace vd {

struct H5mdMetadata {
  std::string author = "vibrodem user";
  std::string creator = "vibrodem";
  std::string creator_version;
  std::string scene_file;
  std::string scene_toml;
  double duration_s = 0;        // the run's length as it ran (--duration-s overrides the scene's)
  std::string command_line;     // how it was started
  std::string run_id;           // one run's outputs and checkpoints carry the same ("" for none)
};

// the run id an output's /parameters carry: none if the file is missing or unreadable, "" if
// it has no id (written before runs had ids)
std::optional<std::string> output_run_id(const std::string& path);

class H5mdWriter {
 public:
  // creates (truncates) the file
  H5mdWriter(const std::string& path, const H5mdMetadata& meta);
  // reopens a file written by an interrupted run for appending: every time-dependent dataset
  // is cut back to its samples with step <= resume_step, /results is removed (rewritten at the
  // end). Throws if the file's scene, engine version or run id differs from meta's.
  static std::unique_ptr<H5mdWriter> reopen(const std::string& path, const H5mdMetadata& meta,
                                            std::uint64_t resume_step);
  ~H5mdWriter();
  H5mdWriter(const H5mdWriter&) = delete;
  H5mdWriter& operator=(const H5mdWriter&) = delete;

  // the grains in permanent-id order: position, velocity, spin (and, on the first call, the
  // constant radius, mass, material); the box (H5MD needs one) is non-periodic, without edges
  void append_snapshot(std::uint64_t step, double time_s, const GrainState& grains);
  // one sample of /observables/NAME: `width` doubles (width 1: a scalar series)
  void append_series(const std::string& name, std::uint64_t step, double time_s,
                     const double* value, std::size_t width, const std::string& unit_si);
  // names the columns of a series of width > 1 (attribute `columns` of its value dataset);
  // before or after its first sample
  void set_series_columns(const std::string& name, const std::vector<std::string>& columns);
  // /results/GROUP/NAME, rows x cols (cols 1: 1-D), with a description attribute
  void write_result(const std::string& group, const std::string& name,
                    const std::vector<double>& data, std::size_t rows, std::size_t cols,
                    const std::string& unit_si, const std::string& description);
  void flush();

 private:
  struct Impl;
  explicit H5mdWriter(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// /h5md (version, author, creator) and /parameters (the scene, the engine's version, the run's
// length and command line): the header of every file vibrodem writes
void write_h5md_header(std::int64_t h5_file, const H5mdMetadata& meta);

// The XDMF 3 companion of a file written here, which ParaView's default XDMF reader opens: a
// temporal collection of the snapshots (position, radius_m, velocity_m_s), or the one /state
// of a `fill` output. ParaView 5.11's XDMF 3 readers read HyperSlab items as empty, so the
// file gains /xdmf/frame_K/{position,velocity}, HDF5 virtual datasets that are views of one
// frame each. Opens the file read-write; the XDMF file appears whole or not at all. The XDMF
// names named_h5md_path: h5md_path itself, or the name a copy written here will be renamed to.
void write_xdmf(const std::string& h5md_path, const std::string& xdmf_path, const std::string& named_h5md_path);
// The same in two steps: the views added to h5md_path and the XDMF text returned, for a
// caller that renames the HDF5 file into place before the XDMF that names its views.
std::string xdmf_views(const std::string& h5md_path, const std::string& xdmf_path, const std::string& named_h5md_path);

// where run and fill put that companion: the output's path with .xdmf for its extension
std::string xdmf_companion(const std::string& h5md_path);

}  // namespace vd
