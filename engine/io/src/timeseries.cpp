#include "grancyl/io/timeseries.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <limits>
#include <span>
#include <system_error>

#include "durable_write.hpp"
#include "grancyl/io/build_info.hpp"
#include "grancyl/io/salvage.hpp"
#include "h5_file.hpp"
#include "salvage_file.hpp"

namespace grancyl::io {

namespace {

using detail::Appendable;
using detail::H5File;

constexpr const char* kFormatName = "grancyl-timeseries";
constexpr int kFormatVersion = 1;
constexpr hsize_t kScalarChunk = 64;  // rows per chunk
constexpr hsize_t kProfileChunk = 16;

// Scalar columns, in file order (docs/timeseries.md).
constexpr std::array<const char*, 6> kDoubles{
    "time", "revolutions", "s_a", "s_r", "kinetic_energy", "particle_steps_per_second"};

std::vector<double> fit(const std::vector<double>& v, std::size_t width) {
  std::vector<double> out(width, kEmptyBin);
  std::copy_n(v.begin(), std::min(width, v.size()), out.begin());
  return out;
}

}  // namespace

struct TimeSeriesWriter::Impl {
  H5File file;
  std::size_t slices, bins;
  Appendable step, bands, axial, radial;
  std::array<Appendable, 6> doubles;  // kDoubles order
  std::string note;

  Impl(H5File f, std::size_t s, std::size_t b, const ProfileGeometry& g)
      : file(std::move(f)), slices(s), bins(b) {
    const int version = kFormatVersion;
    file.write_string_attribute("/", "format", {kFormatName}, true);
    file.write_attribute<int>("/", "format_version", std::span<const int>(&version, 1), true);
    file.write_string_attribute("/", "build_id", {std::string(build_id())}, true);
    step = Appendable::create(file, "/timeseries/step", H5T_NATIVE_INT64, {}, kScalarChunk, 0);
    for (std::size_t k = 0; k < doubles.size(); ++k) {
      doubles[k] = Appendable::create(file, std::string("/timeseries/") + kDoubles[k],
                                      H5T_NATIVE_DOUBLE, {}, kScalarChunk, 0);
    }
    bands = Appendable::create(file, "/timeseries/bands", H5T_NATIVE_INT32, {}, kScalarChunk, 0);
    axial =
        Appendable::create(file, "/profiles/axial", H5T_NATIVE_DOUBLE, {slices}, kProfileChunk, 0);
    radial =
        Appendable::create(file, "/profiles/radial", H5T_NATIVE_DOUBLE, {bins}, kProfileChunk, 0);
    const auto attribute = [&](const char* object, const char* name, double v) {
      if (std::isfinite(v)) file.write_attribute<double>(object, name, std::span(&v, 1), true);
    };
    attribute("/profiles/axial", "drum_length", g.drum_length);
    attribute("/profiles/axial", "slice_width", g.slice_width);
    attribute("/profiles/radial", "bin_depth", g.bin_depth);
  }

  void append(const Sample& s) {
    detail::require_free_space(file.path(), 8 * (8 + slices + bins));
    const std::array<double, 6> v{s.time, s.revolutions,    s.s_a,
                                  s.s_r,  s.kinetic_energy, s.particle_steps_per_second};
    const std::int32_t b = s.bands;
    // Step last: a concurrent reader takes the shortest column, so a row appears whole.
    for (std::size_t k = 0; k < doubles.size(); ++k) doubles[k].append(&v[k]);
    bands.append(&b);
    axial.append(fit(s.axial_profile, slices).data());
    radial.append(fit(s.radial_profile, bins).data());
    step.append(&s.step);
    file.flush();
  }

  void moved_to(const std::filesystem::path& p) {
    file.moved_to(p);
    for (Appendable* a : {&step, &bands, &axial, &radial}) a->moved_to(p);
    for (auto& d : doubles) d.moved_to(p);
  }

  void start_swmr() {
    detail::QuietErrors quiet;
    if (H5Fstart_swmr_write(file.id()) < 0) {
      file.fail_write("", "cannot start SWMR writing (HDF5: " + detail::hdf5_error_text() + ")");
    }
  }

  void close() {
    step = Appendable();
    bands = Appendable();
    axial = Appendable();
    radial = Appendable();
    for (auto& d : doubles) d = Appendable();
    file.close();
  }
};

namespace {

std::string shortest(double v) {
  char buf[32];
  return std::string(buf, std::to_chars(buf, buf + sizeof buf, v).ptr);
}

// Different where both are known (NaN: a file of an older build, which stored no geometry).
bool differs(double stored, double wanted) {
  return std::isfinite(stored) && std::isfinite(wanted) && stored != wanted;
}

// A resumed file must keep its columns' meaning: refuse another slicing of the axis or of the
// depth rather than append rows that cannot be told apart from the old ones.
void check_same_geometry(const std::filesystem::path& path, const TimeSeries& old,
                         std::size_t slices, std::size_t bins, const ProfileGeometry& g) {
  const auto axial = [](std::size_t n, double w) {
    return std::to_string(n) + " slices" + (std::isfinite(w) ? " " + shortest(w) + " wide" : "");
  };
  if (static_cast<std::size_t>(old.axial_slices) != slices ||
      differs(old.geometry.slice_width, g.slice_width) ||
      differs(old.geometry.drum_length, g.drum_length))
    throw OutputMismatch(
        path, "output.axial_bin",
        "(" + axial(static_cast<std::size_t>(old.axial_slices), old.geometry.slice_width) + ")",
        axial(slices, g.slice_width));
  const auto radial = [](std::size_t n, double h) {
    return std::to_string(n) + " depth bins" +
           (std::isfinite(h) ? " " + shortest(h) + " deep" : "");
  };
  if (static_cast<std::size_t>(old.radial_bins) != bins ||
      differs(old.geometry.bin_depth, g.bin_depth))
    throw OutputMismatch(
        path, "output.radial_bin",
        "(" + radial(static_cast<std::size_t>(old.radial_bins), old.geometry.bin_depth) + ")",
        radial(bins, g.bin_depth));
}

}  // namespace

TimeSeriesWriter::TimeSeriesWriter(const std::filesystem::path& path, int axial_slices,
                                   int radial_bins, std::optional<std::int64_t> resume_step,
                                   const ProfileGeometry& geometry) {
  detail::QuietErrors quiet;
  const auto slices = static_cast<std::size_t>(std::max(axial_slices, 0));
  const auto bins = static_cast<std::size_t>(std::max(radial_bins, 0));
  std::error_code ec;
  if (!resume_step || !std::filesystem::exists(path, ec)) {
    impl_ =
        std::make_unique<Impl>(H5File::create(path, detail::Create::kSwmr), slices, bins, geometry);
    impl_->file.flush();
    impl_->start_swmr();
    return;
  }
  // Resume: copy the rows to keep into a fresh file and rename it over the old one. Rewriting
  // (rather than shrinking in place) also recovers a file whose writer died in SWMR mode.
  TimeSeries old;
  std::string note;
  try {
    old = read_timeseries(path);
  } catch (const FileUnavailable&) {
    throw;  // held open elsewhere, or its permissions: not damaged
  } catch (const FileFormatError& e) {
    // Nothing in it reads (salvage_timeseries would copy nothing): kept aside, never replaced.
    const std::filesystem::path aside = detail::set_damaged_aside(path);
    note = std::string(e.what()) + "; moved to " + aside.filename().string() +
           " beside it, starting a new file";
  }
  // Only rows that stay must agree (a fresh start over an old attempt keeps none).
  if (note.empty() && old.rows() > 0 && old.step[0] <= *resume_step)
    check_same_geometry(path, old, slices, bins, geometry);
  // A file of an older build stored no geometry; the same widths over the same drum are the
  // same slices, so its rows get the geometry now given.
  std::filesystem::path tmp = path;
  tmp += ".tmp";
  try {
    impl_ =
        std::make_unique<Impl>(H5File::create(tmp, detail::Create::kSwmr), slices, bins, geometry);
    impl_->note = note;
    for (std::size_t r = 0; r < old.rows() && old.step[r] <= *resume_step; ++r) {
      impl_->append(old.sample(r));
    }
    impl_->start_swmr();
    detail::durable_rename(tmp, path);
    impl_->moved_to(path);  // later errors name timeseries.h5, not the .tmp it was written as
  } catch (...) {
    impl_.reset();
    std::filesystem::remove(tmp, ec);
    throw;
  }
}

TimeSeriesWriter::~TimeSeriesWriter() {
  try {
    close();
  } catch (...) {  // call close() to see the error
  }
}

TimeSeriesWriter::TimeSeriesWriter(TimeSeriesWriter&&) noexcept = default;
TimeSeriesWriter& TimeSeriesWriter::operator=(TimeSeriesWriter&&) noexcept = default;

void TimeSeriesWriter::append(const Sample& sample) {
  detail::QuietErrors quiet;
  if (!impl_) throw std::logic_error("TimeSeriesWriter used after close()");
  impl_->append(sample);
}

void TimeSeriesWriter::sync() {
  if (impl_) impl_->file.sync();
}

void TimeSeriesWriter::close() {
  if (!impl_) return;
  detail::QuietErrors quiet;
  auto impl = std::move(impl_);
  impl->close();
}

std::size_t TimeSeriesWriter::rows() const {
  return impl_ ? impl_->step.rows() : 0;
}

const std::string& TimeSeriesWriter::recovery_note() const {
  static const std::string none;
  return impl_ ? impl_->note : none;
}

Sample TimeSeries::sample(std::size_t r) const {
  Sample s;
  s.step = step.at(r);
  s.time = time[r];
  s.revolutions = revolutions[r];
  s.s_a = s_a[r];
  s.s_r = s_r[r];
  s.kinetic_energy = kinetic_energy[r];
  s.particle_steps_per_second = particle_steps_per_second[r];
  s.bands = bands[r];
  const auto a = static_cast<std::size_t>(axial_slices), b = static_cast<std::size_t>(radial_bins);
  s.axial_profile.assign(axial.begin() + static_cast<std::ptrdiff_t>(r * a),
                         axial.begin() + static_cast<std::ptrdiff_t>((r + 1) * a));
  s.radial_profile.assign(radial.begin() + static_cast<std::ptrdiff_t>(r * b),
                          radial.begin() + static_cast<std::ptrdiff_t>((r + 1) * b));
  return s;
}

TimeSeries read_timeseries(const std::filesystem::path& path) {
  detail::QuietErrors quiet;
  // SWMR read sees a file that a writer still holds; a plain open is the fallback for a copy
  // made with tools that rewrote it in an older format.
  H5File f = [&] {
    try {
      return H5File::open(path, detail::Open::kReadSwmr);
    } catch (const FileFormatError&) {
      return H5File::open(path, detail::Open::kRead);
    }
  }();
  if (!f.has_attribute("/", "format") || f.read_string_attribute1("/", "format") != kFormatName) {
    f.fail_format("/", "not a grancyl time series (no format = \"grancyl-timeseries\" attribute)");
  }
  const auto version = f.read_attribute<int>("/", "format_version");
  if (version.size() != 1 || version[0] != kFormatVersion) {
    f.fail_format("/@format_version", "unsupported time-series format version");
  }
  const Appendable step = Appendable::open(f, "/timeseries/step", {});
  std::vector<Appendable> doubles;
  for (std::size_t k = 0; k < kDoubles.size(); ++k) {
    doubles.push_back(Appendable::open(f, std::string("/timeseries/") + kDoubles[k], {}));
  }
  const Appendable bands = Appendable::open(f, "/timeseries/bands", {});
  const Appendable axial = Appendable::open(f, "/profiles/axial", {}, false);
  const Appendable radial = Appendable::open(f, "/profiles/radial", {}, false);
  if (axial.row_shape().size() != 1) f.fail_format("/profiles/axial", "expected [rows, slices]");
  if (radial.row_shape().size() != 1) f.fail_format("/profiles/radial", "expected [rows, bins]");
  constexpr hsize_t kMaxBins = 1u << 24;  // grancyld allows 4096; far more is damage
  if (axial.row_shape()[0] > kMaxBins)
    f.fail_format("/profiles/axial", "too many slices (file damaged)");
  if (radial.row_shape()[0] > kMaxBins)
    f.fail_format("/profiles/radial", "too many bins (file damaged)");

  // The writer extends the columns one after another: rows every column has are complete.
  hsize_t rows = std::min({step.rows(), bands.rows(), axial.rows(), radial.rows()});
  for (const auto& d : doubles) rows = std::min(rows, d.rows());

  TimeSeries ts;
  ts.axial_slices = static_cast<int>(axial.row_shape()[0]);
  ts.radial_bins = static_cast<int>(radial.row_shape()[0]);
  const auto attribute = [&](const char* object, const char* name) {
    if (!f.has_attribute(object, name)) return std::numeric_limits<double>::quiet_NaN();
    const auto v = f.read_attribute<double>(object, name);
    if (v.size() != 1 || !(v[0] > 0) || !std::isfinite(v[0]))
      f.fail_format(std::string(object) + "@" + name, "expected one positive length");
    return v[0];
  };
  ts.geometry.drum_length = attribute("/profiles/axial", "drum_length");
  ts.geometry.slice_width = attribute("/profiles/axial", "slice_width");
  ts.geometry.bin_depth = attribute("/profiles/radial", "bin_depth");
  ts.step = step.read_rows<std::int64_t>(0, rows);
  const std::array<std::vector<double>*, 6> out{
      &ts.time, &ts.revolutions,    &ts.s_a,
      &ts.s_r,  &ts.kinetic_energy, &ts.particle_steps_per_second};
  for (std::size_t k = 0; k < out.size(); ++k) *out[k] = doubles[k].read_rows<double>(0, rows);
  ts.bands = bands.read_rows<std::int32_t>(0, rows);
  ts.axial = axial.read_rows<double>(0, rows);
  ts.radial = radial.read_rows<double>(0, rows);
  return ts;
}

SalvageReport salvage_timeseries(const std::filesystem::path& path) {
  const auto open = [&] { return read_timeseries(path); };
  const auto copy = [](const TimeSeries& old, const std::filesystem::path& tmp,
                       SalvageReport& report) {
    report.found = old.rows();
    if (old.rows() == 0) return;
    TimeSeriesWriter out(tmp, old.axial_slices, old.radial_bins, std::nullopt, old.geometry);
    for (std::size_t r = 0; r < old.rows(); ++r) out.append(old.sample(r));
    out.close();
    report.kept = old.rows();
  };
  return detail::salvage_file<TimeSeries>(path, open, copy);
}

}  // namespace grancyl::io
