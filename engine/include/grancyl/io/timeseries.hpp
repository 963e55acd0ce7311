// The run's observables over time (one row per Sample) in an HDF5 file that can be read while
// the run goes on: it is written in SWMR mode and flushed after every row (docs/timeseries.md).
#pragma once

#include <cstdint>
#include <filesystem>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "grancyl/io/errors.hpp"
#include "grancyl/records.hpp"

namespace grancyl::io {

// Value of a profile entry that has no data: the observables' "empty slice" marker, also used
// to pad a profile shorter than the file's width.
inline constexpr double kEmptyBin = -1.0;

// What the profile columns cover, stored as attributes of /profiles/axial (drum_length,
// slice_width) and /profiles/radial (bin_depth): axial slice q is [q w, (q + 1) w) along the
// drum's length L (w = L / slices), radial bin k the depths [k h, (k + 1) h) below the fitted
// free surface. NaN: not known (files written before grancyl stored them).
struct ProfileGeometry {
  double drum_length = std::numeric_limits<double>::quiet_NaN();  // L
  double slice_width = std::numeric_limits<double>::quiet_NaN();  // w
  double bin_depth = std::numeric_limits<double>::quiet_NaN();    // h (output.radial_bin)
};

class TimeSeriesWriter {
 public:
  // Profiles are stored axial_slices and radial_bins wide: longer profiles are cut, shorter
  // ones padded with kEmptyBin (the run driver passes ceil(D / radial_bin), the radial
  // profile's own length).
  //
  // Without resume_step the file is created anew. With it (a resumed run) the rows of an
  // existing file with step <= *resume_step are kept and later ones dropped, so a restart from
  // an older checkpoint does not duplicate rows. A file whose profiles have other widths, or
  // another stored geometry, than the ones given throws OutputMismatch (its rows would mean
  // something else than the new ones). An existing file that cannot be read is moved to
  // "<file>.damaged" and a new one started (see recovery_note()).
  TimeSeriesWriter(const std::filesystem::path& file, int axial_slices, int radial_bins,
                   std::optional<std::int64_t> resume_step = std::nullopt,
                   const ProfileGeometry& geometry = {});
  ~TimeSeriesWriter();
  TimeSeriesWriter(TimeSeriesWriter&&) noexcept;
  TimeSeriesWriter& operator=(TimeSeriesWriter&&) noexcept;

  void append(const Sample& sample);  // written and flushed before it returns; WriteError
  void sync();   // fsync what is written (before a checkpoint that relies on it); WriteError
  void close();  // optional; the destructor closes silently

  std::size_t rows() const;
  const std::string& recovery_note() const;  // non-empty when an unreadable file was set aside

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct TimeSeries {
  int axial_slices = 0, radial_bins = 0;
  ProfileGeometry geometry;  // NaN where the file does not say
  std::vector<std::int64_t> step;
  std::vector<double> time, revolutions, s_a, s_r, kinetic_energy, particle_steps_per_second;
  std::vector<std::int32_t> bands;
  std::vector<double> axial;   // rows x axial_slices, row-major (the axial space-time plot)
  std::vector<double> radial;  // rows x radial_bins

  std::size_t rows() const { return step.size(); }
  Sample sample(std::size_t row) const;  // one row as the run driver produced it
};

// Reads every row written so far; works while a writer still has the file open.
// Throws FileFormatError.
TimeSeries read_timeseries(const std::filesystem::path& file);

}  // namespace grancyl::io
