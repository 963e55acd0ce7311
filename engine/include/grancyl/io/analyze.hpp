// `grancyl analyze FILE`: recompute the segregation measures and space-time profiles from a
// snapshot file (H5MD, this project's or another program's) or a checkpoint, with the same
// functions the running engine uses (observables.hpp).
#pragma once

#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "grancyl/io/errors.hpp"

namespace grancyl::io {

// Unset bins are the run's own (output.axial_bin, output.radial_bin of the scene stored in the
// file), so that the measures match the run's time series; without a stored scene 2.5 and 1.0.
struct AnalysisOptions {
  std::optional<double> slice_width;  // S_a slice width and axial profile bin (paper: about 2.5)
  std::optional<double> depth_bin;    // radial profile bin
  int min_band_slices = 2;            // count_bands merging threshold
};

// A bin the options give that is not a positive length or does not fit the drum (the scene
// file's ranges: axial [L / 100000, L], radial [D / 100000, D / 2]). what() is
// "axial bin VALUE: REASON".
struct BinError : std::invalid_argument {
  BinError(bool axial, double value, const std::string& reason);
  bool axial;          // slice_width (else depth_bin)
  double value;        // the bin given
  std::string reason;  // e.g. "wider than the drum (L = 8); allowed range [8e-05, 8]"
};

struct AnalysisRow {
  std::int64_t step = 0;
  double time = 0, revolutions = 0;  // revolutions NaN when the file does not say
  double s_a = 0, s_r = 0;
  int bands = 0;
  std::vector<double> axial_profile;   // big volume fraction per axial slice (-1: empty)
  std::vector<double> radial_profile;  // by depth below the free surface (-1: empty)
};

struct AnalysisResult {
  std::filesystem::path file;
  std::string kind;  // "h5md" or "checkpoint"
  std::size_t particles = 0;
  double drum_diameter = 0, drum_length = 0, b = 0;
  double slice_width = 2.5, depth_bin = 1.0;  // the bins used
  std::string bins_from;                      // "option", "the file's scene" or "default"
  bool periodic = false;              // axially periodic drum: bands are counted round the ring
  std::string selection;              // which particles the file holds
  std::vector<AnalysisRow> rows;      // one per frame
  std::vector<std::string> warnings;  // e.g. a partial selection, a guessed size ratio
};

// Throws FileFormatError for an unreadable or foreign file, BinError for a bin in options
// out of range (std::invalid_argument for one from the file or the defaults that does not
// fit the drum).
AnalysisResult analyze_snapshot_file(const std::filesystem::path& file,
                                     const AnalysisOptions& options = {});

// Tab-separated: '#' header lines (file, geometry, warnings), then one row per frame with
// step, time, revolutions, s_a, s_r, bands.
void write_analysis_table(std::ostream& out, const AnalysisResult& result);
// One row per frame: step, then the axial (radial = false) or radial profile entries.
void write_profiles_table(std::ostream& out, const AnalysisResult& result, bool radial);

}  // namespace grancyl::io
