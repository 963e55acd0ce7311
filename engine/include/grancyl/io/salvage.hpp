// What a damaged output file still holds, kept in the run's own file: a writer killed
// mid-write (or a failed write) can leave a snapshot file or time series that cannot be
// appended to in place but whose earlier frames or rows still read. Salvage moves the damaged
// file to "<file>.damaged" (.damaged.2, ...: damaged_name) and writes at `file` a new one
// with what could be read, so readers of the run's snapshots.h5 and timeseries.h5 see its
// history whole, and a resume then appends to the new file as to any other.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>

namespace grancyl::io {

struct SalvageReport {
  std::string original;         // the file's name ("snapshots.h5")
  std::filesystem::path aside;  // where the damaged file went
  std::size_t kept = 0;         // frames (rows) copied into the new file at the old name
  std::size_t found = 0;        // frames (rows) the damaged file claims; 0 if it does not open
  std::string stopped;          // why copying stopped before `found`, if it did
  // "moved to snapshots.h5.damaged; its 12 frames copied into a new snapshots.h5", or what
  // could not be kept, for a log. `unit` is "frame" or "row".
  std::string describe(const std::string& unit) const;
};

// The frames of an H5MD snapshot file this library wrote, in order up to the first that does
// not read whole (every element's row, at increasing steps), copied with the file's particle
// rows, selection, /parameters (its build_id too), author, creator version, velocities and
// compression. The new file has no XDMF views or sidecar: the resume that follows writes
// them. With no frame to keep, or no room for the copy (`stopped` says why), the file is only
// moved aside. The copy is written as "<file>.salvage.tmp" and renamed over `file` after the
// damaged file has its new name, so a crash at any point leaves `file` the damaged file or
// the copy. Throws FileUnavailable (another process holds the file, permissions: nothing is
// moved) and WriteError (it could not be moved: it stays at `file`).
SalvageReport salvage_snapshots(const std::filesystem::path& file);

// The rows of a time series that read_timeseries() still reads, copied into a new file in the
// same way; with none, the file is only moved aside. Throws as salvage_snapshots().
SalvageReport salvage_timeseries(const std::filesystem::path& file);

}  // namespace grancyl::io
