// Particle snapshots as H5MD 1.1 files (layout in docs/h5md.md), readable by MDAnalysis, h5py
// and, through the XDMF sidecar "<file>.xmf", ParaView. Positions and velocities are single
// precision (checkpoints keep the exact state).
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "grancyl/io/errors.hpp"
#include "grancyl/records.hpp"
#include "grancyl/scene.hpp"

namespace grancyl::io {

// Which particles a snapshot file holds. The set is fixed per file so every frame has the same
// rows (H5MD and MDAnalysis want that): it is resolved against the first frame written (a slab
// takes the particles inside it at that moment and follows them afterwards) and stored in the
// file. Rows are ordered by particle id.
struct Selection {
  enum class Kind {
    kAll,
    kRandomFraction,
    kStridedFraction,
    kSpecies,
    kAxialSlab,
    kRadialSlab,
    kIds
  };
  Kind kind = Kind::kAll;
  double fraction = 1.0;           // kRandomFraction, kStridedFraction
  std::uint64_t seed = 1;          // kRandomFraction: same seed, same ids, whatever N
  int species = 0;                 // kSpecies
  double lo = 0, hi = 0;           // kAxialSlab: z in [lo, hi]; kRadialSlab: sqrt(x^2+y^2)
  std::vector<std::uint32_t> ids;  // kIds
  std::string note;                // kIds: what chose them, kept in the description

  static Selection all() { return {}; }
  static Selection random_fraction(double fraction, std::uint64_t seed);
  static Selection strided_fraction(double fraction);  // every round(1/fraction)-th id
  static Selection of_species(int species);
  static Selection axial_slab(double z0, double z1);
  static Selection radial_slab(double r0, double r1);
  static Selection id_list(std::vector<std::uint32_t> ids);

  std::string describe() const;  // stored in the file, e.g. "axial slab z in [10, 20]"
  // Ids the selection takes from this frame, ascending. Throws std::invalid_argument if the
  // result is empty or an explicit id is not in the frame.
  std::vector<std::uint32_t> resolve(const Frame& frame) const;
};

// What a snapshot file records of the drum (/parameters and the box): all the writer needs to
// know of the scene.
struct SnapshotGeometry {
  double drum_diameter = 0, drum_length = 0;  // D, L: the box is D x D x L
  bool periodic = false;                      // the box is periodic along z
  double size_ratio = 1.8;                    // b, /parameters@size_ratio
};
inline SnapshotGeometry snapshot_geometry(const Scene& scene) {
  return {scene.drum.diameter, scene.drum.length, scene.drum.periodic, scene.fill.b};
}

struct H5mdOptions {
  Selection selection;
  int deflate = 0;  // gzip level 0 (none) .. 9, with byte shuffling
  bool velocities = true;
  bool xdmf = true;    // keep "<file>.xmf" up to date for ParaView
  std::string author;  // /h5md/author@name (mandatory in H5MD); empty: the user running it
};

// Appends frames to one H5MD file. Each write() is flushed, so the file is complete after
// every frame. Not thread-safe; one writer per file.
class H5mdWriter {
 public:
  // Creates the file (replacing an old one). `scene_toml` is kept in /parameters.
  H5mdWriter(const std::filesystem::path& file, const SnapshotGeometry& geometry,
             H5mdOptions options = {}, std::string_view scene_toml = {});
  H5mdWriter(const std::filesystem::path& file, const Scene& scene, H5mdOptions options = {},
             std::string_view scene_toml = {})
      : H5mdWriter(file, snapshot_geometry(scene), std::move(options), scene_toml) {}
  // For a resumed run: reopens a file this class wrote, drops frames with step > resume_step
  // (a restart from an older checkpoint) and appends after the rest, keeping the file's own
  // selection, velocities and compression; /parameters/scene_toml becomes `scene_toml`. A
  // missing file, one without frames yet, or any file when resume_step < 0 (a fresh start) is
  // created as the constructor would. The last frames that are not all on disk (a writer killed
  // in HDF5's flush) are dropped, at most 4, as recovery_note() says. A file that cannot be
  // reopened is moved to
  // "<file>.damaged" (.damaged.2, ...; as the failed reopen left it) and the frames that still
  // read are copied into a new file at `file` (salvage_snapshots, grancyl/io/salvage.hpp), which
  // is then resumed, or a new one started if none read, as recovery_note() then says; a file
  // another process holds open throws FileUnavailable.
  static H5mdWriter resume(const std::filesystem::path& file, std::int64_t resume_step,
                           const SnapshotGeometry& geometry, H5mdOptions options = {},
                           std::string_view scene_toml = {});
  static H5mdWriter resume(const std::filesystem::path& file, std::int64_t resume_step,
                           const Scene& scene, H5mdOptions options = {},
                           std::string_view scene_toml = {}) {
    return resume(file, resume_step, snapshot_geometry(scene), std::move(options), scene_toml);
  }
  ~H5mdWriter();
  H5mdWriter(H5mdWriter&&) noexcept;
  H5mdWriter& operator=(H5mdWriter&&) noexcept;

  // Frames must come with increasing steps. Throws WriteError, std::invalid_argument.
  void write(const Frame& frame);
  void sync();   // fsync the frames written (before a checkpoint relies on them); WriteError
  void close();  // optional; the destructor closes too (silently)

  std::size_t frames() const;
  std::optional<std::int64_t> first_frame_step() const;    // none before the first frame
  const std::vector<std::uint32_t>& selected_ids() const;  // empty before the first frame
  const std::string& recovery_note() const;  // empty unless resume() set a damaged file aside

 private:
  struct Impl;
  explicit H5mdWriter(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// ---- reading ------------------------------------------------------------------------------

struct SnapshotFrame {
  std::int64_t step = 0;
  double time = 0;
  double revolutions = 0;  // NaN when the file has no /observables/revolutions
  std::vector<double> x, y, z;
  std::vector<double> vx, vy, vz;     // empty without velocities
  std::vector<double> diameter;       // empty when absent
  std::vector<std::uint8_t> species;  // empty when absent
  std::vector<std::uint32_t> id;      // empty when absent
};

struct SnapshotInfo {
  std::string group;  // particle group read ("all" for grancyl files)
  std::size_t frames = 0, particles = 0;
  double drum_diameter = 0, drum_length = 0;  // /parameters, else the box edges (x, z)
  bool periodic = false;                      // box boundary along z
  std::optional<double> b;                    // /parameters@size_ratio when present
  std::string selection;                      // "all", "random fraction 0.1 (seed 3)", ...
  std::string scene_toml;                     // empty when absent
  std::string creator;                        // /h5md/creator@name and version
  std::string author;                         // /h5md/author@name; empty when absent
};

// Reads H5MD files frame by frame (grancyl's own and other programs' with a position element).
// Throws FileFormatError.
class H5mdReader {
 public:
  explicit H5mdReader(const std::filesystem::path& file);
  ~H5mdReader();
  H5mdReader(H5mdReader&&) noexcept;
  H5mdReader& operator=(H5mdReader&&) noexcept;
  const SnapshotInfo& info() const;
  SnapshotFrame frame(std::size_t index) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct SnapshotFile {
  SnapshotInfo info;
  std::vector<SnapshotFrame> frames;
};
SnapshotFile read_h5md(const std::filesystem::path& file);  // every frame, in memory

}  // namespace grancyl::io
