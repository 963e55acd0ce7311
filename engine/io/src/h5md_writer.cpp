#include <pwd.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdlib>
#include <stdexcept>

#include "durable_write.hpp"
#include "grancyl/io/build_info.hpp"
#include "grancyl/io/h5md.hpp"
#include "grancyl/io/salvage.hpp"
#include "h5_file.hpp"
#include "h5md_layout.hpp"
#include "xdmf.hpp"

namespace grancyl::io {

namespace {

using detail::Appendable;
using detail::H5File;
using detail::h5md_element;
using detail::Shape;

constexpr hsize_t kStepChunk = 256;  // rows per chunk of the small per-frame datasets
constexpr int kMaxTornFrames = 4;    // unreadable frames at the end a resume drops by itself

// H5MD's author is a person: the account running the process (its passwd entry, else $USER,
// as in a container whose uid has no entry), and the program's name only when neither exists.
std::string user_running_this() {
  std::array<char, 4096> buf{};
  passwd entry{};
  passwd* found = nullptr;
  if (getpwuid_r(geteuid(), &entry, buf.data(), buf.size(), &found) == 0 && found) {
    // H5MD's author is a real name: the GECOS field's first part, where there is one.
    const std::string gecos = found->pw_gecos ? found->pw_gecos : "";
    const std::string full = gecos.substr(0, gecos.find(','));
    if (!full.empty()) return full;
    if (found->pw_name && *found->pw_name) return found->pw_name;
  }
  if (const char* user = std::getenv("USER"); user && *user) return user;
  return "grancyl";
}

}  // namespace

struct H5mdWriter::Impl {
  H5File file;
  bool velocities = true, xdmf = true;
  int deflate = 0;
  Selection selection;
  std::vector<std::uint32_t> ids;  // selected, ascending; empty until the first frame
  std::vector<double> times;       // for the sidecar
  std::int64_t last_step = 0;
  std::int64_t first_step = 0;  // of frame 0, when there is one
  Appendable step, time, position, velocity, species, diameter, id, edges, revolutions;
  std::array<double, 9> box{};  // diag(D, D, L)
  bool periodic = false;        // the box's z boundary

  std::string note;  // what resume() did to a damaged file, if anything

  explicit Impl(H5File f) : file(std::move(f)) {}
  void reopen(std::int64_t resume_step, bool keep_xdmf, std::string_view scene_toml);

  // Datasets are made at the first frame, when the number of rows is known. The box goes with
  // them: H5MD lets a box leave out its edges only if no boundary is periodic, so a file closed
  // before its first frame has no particles group at all rather than a box without edges.
  void create_elements() {
    const hsize_t n = ids.size();
    file.make_group(h5md_element("box"));
    const int dimension = 3;
    file.write_attribute<int>(h5md_element("box"), "dimension", std::span<const int>(&dimension, 1),
                              true);
    file.write_string_attribute(h5md_element("box"), "boundary",
                                {"none", "none", periodic ? "periodic" : "none"});
    step = Appendable::create(file, h5md_element("position/step"), H5T_NATIVE_INT64, {}, kStepChunk,
                              0);
    time = Appendable::create(file, h5md_element("position/time"), H5T_NATIVE_DOUBLE, {},
                              kStepChunk, 0);
    position = Appendable::create(file, h5md_element("position/value"), H5T_NATIVE_FLOAT, {n, 3}, 1,
                                  deflate);
    if (velocities) {
      velocity = Appendable::create(file, h5md_element("velocity/value"), H5T_NATIVE_FLOAT, {n, 3},
                                    1, deflate);
    }
    species =
        Appendable::create(file, h5md_element("species/value"), H5T_NATIVE_UINT8, {n}, 1, deflate);
    diameter =
        Appendable::create(file, h5md_element("diameter/value"), H5T_NATIVE_FLOAT, {n}, 1, deflate);
    id = Appendable::create(file, h5md_element("id/value"), H5T_NATIVE_INT32, {n}, 1, deflate);
    // The box as a 3x3 matrix: H5MD allows a vector for a rectangular box, but MDAnalysis
    // reads only the matrix form.
    edges = Appendable::create(file, h5md_element("box/edges/value"), H5T_NATIVE_DOUBLE, {3, 3},
                               kStepChunk, 0);
    revolutions = Appendable::create(file, "/observables/revolutions/value", H5T_NATIVE_DOUBLE, {},
                                     kStepChunk, 0);
    // H5MD: elements sampled together share one step and one time dataset (hard links).
    std::vector<std::string> sharing{h5md_element("species"), h5md_element("diameter"),
                                     h5md_element("id"), h5md_element("box/edges"),
                                     "/observables/revolutions"};
    if (velocities) sharing.push_back(h5md_element("velocity"));
    for (const auto& e : sharing) {
      file.hard_link(h5md_element("position/step"), e + "/step");
      file.hard_link(h5md_element("position/time"), e + "/time");
    }
    file.write<std::uint32_t>("/parameters/selected_ids", std::span<const std::uint32_t>(ids), {n});
  }

  // Vertex k of the sidecar's Polyvertex topology is row k (explicit: Xdmf3 makes no cells
  // from an implicit one).
  void write_connectivity() {
    if (!xdmf || file.has("/xdmf/connectivity")) return;
    std::vector<std::int32_t> c(ids.size());
    for (std::size_t k = 0; k < c.size(); ++k) c[k] = static_cast<std::int32_t>(k);
    file.write<std::int32_t>("/xdmf/connectivity", std::span<const std::int32_t>(c), {c.size()});
  }

  void open_elements() {
    const hsize_t n = ids.size();
    step = Appendable::open(file, h5md_element("position/step"), {});
    time = Appendable::open(file, h5md_element("position/time"), {});
    position = Appendable::open(file, h5md_element("position/value"), {n, 3});
    velocities = file.has(h5md_element("velocity/value"));
    if (velocities) velocity = Appendable::open(file, h5md_element("velocity/value"), {n, 3});
    species = Appendable::open(file, h5md_element("species/value"), {n});
    diameter = Appendable::open(file, h5md_element("diameter/value"), {n});
    id = Appendable::open(file, h5md_element("id/value"), {n});
    edges = Appendable::open(file, h5md_element("box/edges/value"), {3, 3});
    revolutions = Appendable::open(file, "/observables/revolutions/value", {});
  }

  std::vector<Appendable*> values() {
    std::vector<Appendable*> v{&position, &species, &diameter, &id, &edges, &revolutions};
    if (velocities) v.push_back(&velocity);
    return v;
  }

  struct ViewedElement {
    const char* name;
    hid_t type;
    bool vector;
  };
  std::vector<ViewedElement> viewed() const {
    std::vector<ViewedElement> v{{"position", H5T_NATIVE_FLOAT, true},
                                 {"species", H5T_NATIVE_UINT8, false},
                                 {"diameter", H5T_NATIVE_FLOAT, false},
                                 {"id", H5T_NATIVE_INT32, false}};
    if (velocities) v.push_back({"velocity", H5T_NATIVE_FLOAT, true});
    return v;
  }

  // Per-frame views for the XDMF sidecar (see xdmf.hpp), those missing only: a writer killed
  // among a frame's views leaves some of them made.
  void add_views(std::size_t frame) {
    const hsize_t n = ids.size();
    for (const auto& e : viewed()) {
      const std::string view = detail::frame_view(e.name, frame);
      if (file.has(view)) continue;
      file.make_row_view(view, h5md_element(e.name) + "/value", e.type, frame,
                         e.vector ? Shape{n, 3} : Shape{n});
    }
  }

  void remove_views_from(std::size_t frame) {
    for (const auto& e : viewed()) {
      for (std::size_t k = frame; file.has(detail::frame_view(e.name, k)); ++k) {
        file.unlink(detail::frame_view(e.name, k));
      }
    }
  }

  void update_xdmf(bool whole) {
    if (!xdmf || ids.empty()) return;
    detail::XdmfLayout l;
    l.h5_name = file.path().filename().string();
    l.particles = ids.size();
    l.times = times;
    l.velocities = velocities;
    if (whole)
      detail::write_xdmf(file.path(), l);
    else
      detail::append_xdmf_frame(file.path(), l);
  }

  void write(const Frame& f);

  // Whether every element's row of frame k is on disk and reads (its chunks indexed, inside
  // the file, decompressing), and its step, time and box are what a written frame has (those
  // share chunks of kStepChunk rows, where a row never written reads as 0).
  bool frame_reads(hsize_t k, const std::vector<std::int64_t>& steps,
                   const std::vector<double>& frame_times) const {
    if (k > 0 && (steps[k] <= steps[k - 1] || !(frame_times[k] > frame_times[k - 1]))) return false;
    try {
      for (const Appendable* a : {&position, &velocity, &species, &diameter, &id}) {
        if (a->id() >= 0 && !a->row_stored(k)) return false;
      }
      // The first row of a kStepChunk chunk: the chunk itself must be there.
      if (k % kStepChunk == 0) {
        for (const Appendable* a : {&step, &time, &edges, &revolutions})
          if (!a->row_stored(k)) return false;
      }
      for (const Appendable* a : {&position, &velocity}) {
        if (a->id() >= 0) (void)a->read_rows<float>(k, 1);
      }
      if (edges.read_rows<double>(k, 1) != std::vector<double>(box.begin(), box.end()))
        return false;
      (void)species.read_rows<std::uint8_t>(k, 1);
      (void)diameter.read_rows<float>(k, 1);
      (void)id.read_rows<std::int32_t>(k, 1);
      (void)revolutions.read_rows<double>(k, 1);
      return true;
    } catch (const FileFormatError&) {
      return false;
    }
  }
};

void H5mdWriter::Impl::write(const Frame& f) {
  const std::size_t n = f.id.size();
  if (f.x.size() != n || f.y.size() != n || f.z.size() != n || f.species.size() != n ||
      f.diameter.size() != n) {
    throw std::invalid_argument("frame arrays differ in length");
  }
  if (velocities && (f.vx.size() != n || f.vy.size() != n || f.vz.size() != n)) {
    throw std::invalid_argument("frame has no velocities but the snapshot file stores them");
  }
  if (!times.empty() && f.step <= last_step) {
    throw std::invalid_argument("snapshot frames must have increasing steps (got " +
                                std::to_string(f.step) + " after " + std::to_string(last_step) +
                                ")");
  }
  // Before HDF5 touches the disk: a write that fails inside HDF5 can leave it unclosable.
  detail::require_free_space(file.path(), 40 * std::max<std::size_t>(ids.size(), n));
  if (ids.empty()) {
    ids = selection.resolve(f);
    create_elements();
    write_connectivity();
  }
  // Row k of every dataset is particle ids[k], wherever the engine has moved it.
  std::uint32_t max_id = 0;
  for (std::uint32_t i : f.id) max_id = std::max(max_id, i);
  std::vector<std::int64_t> where(static_cast<std::size_t>(max_id) + 1, -1);
  for (std::size_t k = 0; k < n; ++k) where[f.id[k]] = static_cast<std::int64_t>(k);

  const std::size_t m = ids.size();
  std::vector<float> pos(3 * m), vel(velocities ? 3 * m : 0), diam(m);
  std::vector<std::uint8_t> spec(m);
  std::vector<std::int32_t> idv(m);
  for (std::size_t r = 0; r < m; ++r) {
    const std::int64_t k = ids[r] < where.size() ? where[ids[r]] : -1;
    if (k < 0) {
      throw std::invalid_argument("frame lacks selected particle id " + std::to_string(ids[r]));
    }
    const auto u = static_cast<std::size_t>(k);
    pos[3 * r] = f.x[u];
    pos[3 * r + 1] = f.y[u];
    pos[3 * r + 2] = f.z[u];
    if (velocities) {
      vel[3 * r] = f.vx[u];
      vel[3 * r + 1] = f.vy[u];
      vel[3 * r + 2] = f.vz[u];
    }
    diam[r] = f.diameter[u];
    spec[r] = f.species[u];
    idv[r] = static_cast<std::int32_t>(ids[r]);
  }
  step.append(&f.step);
  time.append(&f.time);
  position.append(pos.data());
  if (velocities) velocity.append(vel.data());
  species.append(spec.data());
  diameter.append(diam.data());
  id.append(idv.data());
  edges.append(box.data());
  revolutions.append(&f.revolutions);
  if (xdmf) add_views(times.size());
  file.flush();
  times.push_back(f.time);
  if (times.size() == 1) first_step = f.step;
  last_step = f.step;
  update_xdmf(false);
}

H5mdWriter::H5mdWriter(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

H5mdWriter::H5mdWriter(const std::filesystem::path& path, const SnapshotGeometry& geometry,
                       H5mdOptions options, std::string_view scene_toml) {
  detail::QuietErrors quiet;
  impl_ = std::make_unique<Impl>(H5File::create(path));
  Impl& w = *impl_;
  w.velocities = options.velocities;
  w.xdmf = options.xdmf;
  w.deflate = std::clamp(options.deflate, 0, 9);
  w.selection = options.selection;
  const double D = geometry.drum_diameter, L = geometry.drum_length;
  w.box = {D, 0, 0, 0, D, 0, 0, 0, L};
  w.periodic = geometry.periodic;
  H5File& f = w.file;

  f.make_group("/h5md");
  const std::array<int, 2> h5md_version{1, 1};
  f.write_attribute<int>("/h5md", "version", h5md_version);
  f.make_group("/h5md/author");
  const std::string author = options.author.empty() ? user_running_this() : options.author;
  f.write_string_attribute("/h5md/author", "name", {author}, true);
  f.make_group("/h5md/creator");
  f.write_string_attribute("/h5md/creator", "name", {"grancyl"}, true);
  f.write_string_attribute("/h5md/creator", "version", {std::string(version())}, true);

  f.make_group("/parameters");
  const double b = geometry.size_ratio;
  const int periodic = geometry.periodic ? 1 : 0;
  f.write_attribute<double>("/parameters", "drum_diameter", std::span<const double>(&D, 1), true);
  f.write_attribute<double>("/parameters", "drum_length", std::span<const double>(&L, 1), true);
  f.write_attribute<double>("/parameters", "size_ratio", std::span<const double>(&b, 1), true);
  f.write_attribute<int>("/parameters", "periodic", std::span<const int>(&periodic, 1), true);
  f.write_string_attribute("/parameters", "selection", {w.selection.describe()}, true);
  f.write_string_attribute("/parameters", "build_id", {std::string(build_id())}, true);
  f.write_string("/parameters/scene_toml", std::string(scene_toml));
  f.flush();
}

H5mdWriter H5mdWriter::resume(const std::filesystem::path& path, std::int64_t resume_step,
                              const SnapshotGeometry& geometry, H5mdOptions options,
                              std::string_view scene_toml) {
  detail::QuietErrors quiet;
  std::error_code ec;
  // A fresh start (resume_step < 0) owes nothing to an earlier attempt's file: its particle
  // set, box and parameters may be another scene's.
  if (resume_step < 0 || !std::filesystem::exists(path, ec)) {
    // Nor its sidecar, which would describe datasets this file no longer has.
    std::filesystem::remove(std::filesystem::path(path.string() + ".xmf"), ec);
    return H5mdWriter(path, geometry, options, scene_toml);
  }
  // Damaged (a writer killed mid-write): the frames that still read go into a new file at the
  // same name (salvage_snapshots), which is then reopened as any other; the damaged file is
  // kept beside it.
  std::string note;
  bool salvaged = false;
  const auto salvage = [&](const std::exception& e) {
    const SalvageReport s = salvage_snapshots(path);
    note = std::string(e.what()) + "; " + s.describe("frame");
    salvaged = s.kept > 0;
  };
  std::unique_ptr<Impl> impl;
  try {
    impl = std::make_unique<Impl>(H5File::open(path, detail::Open::kReadWrite));
  } catch (const FileUnavailable&) {
    throw;  // held open elsewhere, or its permissions: nothing wrong with the file
  } catch (const FileFormatError& e) {
    salvage(e);
  }
  if (impl) {
    // A readable file of another kind is not this writer's to move.
    if (!impl->file.has("/h5md") || !impl->file.has("/parameters"))
      impl->file.fail_format("/parameters", "not a grancyl snapshot file");
    if (!impl->file.has("/parameters/selected_ids")) {
      impl.reset();  // no frame was ever written: start afresh
    } else {
      try {
        impl->reopen(resume_step, options.xdmf, scene_toml);
        return H5mdWriter(std::move(impl));
      } catch (const FileFormatError& e) {
        impl.reset();  // closes the file before it is moved
        salvage(e);
      } catch (const WriteError& e) {
        // An in-place HDF5 edit the damage refused ("cannot remove" a sidecar view whose
        // object header a kill left half-written); a full disk or a permission is not damage,
        // nor is a sidecar (.xmf) that cannot be written.
        if (environment_error(e.what()) || e.file() != path) throw;
        impl.reset();
        salvage(e);
      }
    }
  }
  if (salvaged) {
    // The copy is this writer's own layout; should even it not reopen, start afresh.
    try {
      impl = std::make_unique<Impl>(H5File::open(path, detail::Open::kReadWrite));
      impl->reopen(resume_step, options.xdmf, scene_toml);
      impl->note = std::move(note);
      return H5mdWriter(std::move(impl));
    } catch (const FileFormatError& e) {
      impl.reset();
      note += "; the copy did not reopen (" + std::string(e.what()) + ")";
    }
  }
  H5mdWriter fresh(path, geometry, options, scene_toml);
  fresh.impl_->note = std::move(note);
  return fresh;
}

void H5mdWriter::Impl::reopen(std::int64_t resume_step, bool keep_xdmf,
                              std::string_view scene_toml) {
  xdmf = keep_xdmf;
  ids = file.read_1d<std::uint32_t>("/parameters/selected_ids", -1);
  open_elements();
  // The box is the drum's (/parameters), which every frame's edges repeat; a file without
  // those attributes takes its first frame's.
  const auto D = file.has_attribute("/parameters", "drum_diameter")
                     ? file.read_attribute<double>("/parameters", "drum_diameter")
                     : std::vector<double>{};
  const auto L = file.has_attribute("/parameters", "drum_length")
                     ? file.read_attribute<double>("/parameters", "drum_length")
                     : std::vector<double>{};
  if (D.size() == 1 && L.size() == 1) {
    box = {D[0], 0, 0, 0, D[0], 0, 0, 0, L[0]};
  } else {
    const auto first_edges = edges.read_rows<double>(0, std::min<hsize_t>(edges.rows(), 1));
    if (first_edges.size() == 9) std::copy_n(first_edges.begin(), 9, box.begin());
  }
  const auto steps = step.read_all<std::int64_t>();
  const auto frame_times = time.read_all<double>();
  auto keep = static_cast<hsize_t>(std::upper_bound(steps.begin(), steps.end(), resume_step) -
                                   steps.begin());
  // A writer killed part-way through a frame leaves the elements of different lengths (step
  // is appended first): keep the frames every element holds, as the time series keeps rows.
  keep = std::min<hsize_t>(keep, frame_times.size());
  for (Appendable* a : values()) keep = std::min(keep, a->rows());
  // The frames just before the kill may be listed but not all on disk (a chunk indexed beyond
  // the end of the file): the last ones that do not read whole are dropped as well; more than
  // a few is no longer a cut-off write, and the file is salvaged instead (resume()).
  // Before any edit: a check that fails leaves the file as it was for the salvage.
  const hsize_t listed = keep;
  int torn = 0;
  for (; keep > 0 && !frame_reads(keep - 1, steps, frame_times); ++torn, --keep)
    if (torn == kMaxTornFrames)
      file.fail_format(
          h5md_element("position/value"),
          "more than " + std::to_string(kMaxTornFrames) + " unreadable frames at its end");
  if (torn > 0) {
    // Frames up to the checkpoint resumed from were synced before it was written: one of
    // those not whole is damage, lost; later ones the run writes again.
    const std::int64_t first = steps[keep], last = steps[listed - 1];
    note = file.path().filename().string() + ": dropped the last " + std::to_string(torn) +
           " frame" +
           (torn == 1 ? " (step " + std::to_string(first)
                      : "s (steps " + std::to_string(first) + ".." + std::to_string(last)) +
           "), not all on disk; " +
           (first <= resume_step ? "lost, as they were before the checkpoint resumed from"
                                 : "the run writes them again");
  }
  detail::require_free_space(file.path(), 64 * 1024);  // the edits below are small
  for (Appendable* a : values()) a->resize(keep);
  step.resize(keep);
  time.resize(keep);
  remove_views_from(keep);
  write_connectivity();
  if (xdmf) {
    // Views are made in frame order, so a file with as many as frames lacks them at most in
    // its last few (a kill among them); one with fewer (a salvaged copy, xdmf turned on) gets
    // them all.
    bool all_there = true;
    for (const auto& e : viewed())
      all_there = all_there && file.has(std::string("/xdmf/") + e.name) &&
                  file.children(std::string("/xdmf/") + e.name).size() >= keep;
    const hsize_t from = all_there && keep > kMaxTornFrames + 1 ? keep - kMaxTornFrames - 1 : 0;
    for (hsize_t k = from; k < keep; ++k) add_views(k);
  }
  // The scene as resumed (an edited output.axial_bin, a steered Omega): what readers of the
  // file (grancyl analyze) take as the run's scene from now on.
  const std::string toml(scene_toml);
  if (!toml.empty() &&
      (!file.has("/parameters/scene_toml") || file.read_string("/parameters/scene_toml") != toml)) {
    file.unlink("/parameters/scene_toml");
    file.write_string("/parameters/scene_toml", toml);
  }
  times.assign(frame_times.begin(), frame_times.begin() + static_cast<std::ptrdiff_t>(keep));
  last_step = keep > 0 ? steps[keep - 1] : 0;
  first_step = keep > 0 ? steps[0] : 0;
  file.flush();
  update_xdmf(true);
}

H5mdWriter::~H5mdWriter() {
  try {
    close();
  } catch (...) {  // a destructor must not throw; close() explicitly to see the error
  }
}

H5mdWriter::H5mdWriter(H5mdWriter&&) noexcept = default;
H5mdWriter& H5mdWriter::operator=(H5mdWriter&&) noexcept = default;

void H5mdWriter::write(const Frame& frame) {
  detail::QuietErrors quiet;
  if (!impl_) throw std::logic_error("H5mdWriter used after close()");
  impl_->write(frame);
}

void H5mdWriter::sync() {
  if (impl_) impl_->file.sync();
}

void H5mdWriter::close() {
  if (!impl_) return;
  detail::QuietErrors quiet;
  auto impl = std::move(impl_);
  // Datasets first: the file closes for real only when nothing in it is open.
  for (Appendable* a : impl->values()) *a = Appendable();
  impl->step = Appendable();
  impl->time = Appendable();
  impl->file.close();
}

std::size_t H5mdWriter::frames() const {
  return impl_ ? impl_->times.size() : 0;
}

std::optional<std::int64_t> H5mdWriter::first_frame_step() const {
  if (frames() == 0) return std::nullopt;
  return impl_->first_step;
}

const std::vector<std::uint32_t>& H5mdWriter::selected_ids() const {
  static const std::vector<std::uint32_t> none;
  return impl_ ? impl_->ids : none;
}

const std::string& H5mdWriter::recovery_note() const {
  static const std::string none;
  return impl_ ? impl_->note : none;
}

}  // namespace grancyl::io
