#include "h5_file.hpp"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <numeric>
#include <optional>
#include <system_error>

namespace grancyl::io::detail {

void Hid::reset() {
  if (id_ >= 0) {
    QuietErrors quiet;
    if (H5Iis_valid(id_) > 0) H5Idec_ref(id_);
    id_ = H5I_INVALID_HID;
  }
}

QuietErrors::QuietErrors() {
  H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
}

QuietErrors::~QuietErrors() {
  H5Eset_auto2(H5E_DEFAULT, func_, data_);
}

namespace {

herr_t collect_error(unsigned /*n*/, const H5E_error2_t* e, void* data) {
  auto* out = static_cast<std::vector<std::string>*>(data);
  if (e && e->desc && *e->desc) out->emplace_back(e->desc);
  return 0;
}

std::string with_hdf5(const std::string& problem) {
  const std::string t = hdf5_error_text();
  return t.empty() ? problem : problem + " (HDF5: " + t + ")";
}

std::string type_text(hid_t t) {
  const H5T_class_t c = H5Tget_class(t);
  const std::size_t bits = H5Tget_size(t) * 8;
  switch (c) {
    case H5T_INTEGER:
      return (H5Tget_sign(t) == H5T_SGN_NONE ? "uint" : "int") + std::to_string(bits);
    case H5T_FLOAT:
      return "float" + std::to_string(bits);
    case H5T_STRING:
      return "string";
    case H5T_COMPOUND:
      return "compound";
    case H5T_ENUM:
      return "enum";
    default:
      return "type class " + std::to_string(static_cast<int>(c));
  }
}

hsize_t elements(const Shape& s) {
  return std::accumulate(s.begin(), s.end(), hsize_t{1}, std::multiplies<>());
}

// product(s) * unit, or nullopt when it does not fit in 64 bits (a damaged dataspace).
std::optional<hsize_t> checked_bytes(const Shape& s, hsize_t unit) {
  hsize_t n = unit;
  for (hsize_t d : s)
    if (__builtin_mul_overflow(n, d, &n)) return std::nullopt;
  return n;
}

// Data of this many bytes may be fill values (never written) rather than stored data: reading
// it costs memory the file does not account for, but never more than this.
constexpr hsize_t kFillSlack = hsize_t{4} << 20;
// The most a chunk can grow through decompression (deflate's limit is about 1032:1).
constexpr hsize_t kMaxExpansion = 1100;

constexpr unsigned kSwmrReadAttempts = 24;

bool changes_size(H5Z_filter_t f) {
  return f != H5Z_FILTER_SHUFFLE && f != H5Z_FILTER_FLETCHER32;
}

hsize_t file_bytes(const std::filesystem::path& file) {
  std::error_code ec;
  const auto n = std::filesystem::file_size(file, ec);
  return ec ? ~hsize_t{0} : static_cast<hsize_t>(n);
}

// A dataset's dataspace, type and storage must agree before anything is allocated or read for
// it: `dims` of the stored type may need at most what the file stores for it (expanded by a
// compressing filter), plus a little fill. A damaged dataspace (2^50 elements) is then a
// FileFormatError, not std::bad_alloc; a compact dataset whose stored data is shorter than
// its dataspace (HDF5 would read past its own buffer) is one too. `rows`: a time series, whose
// rows count as a byte at least (so that rows of zero width are bounded too) and whose newest
// row may not be stored yet (a writer extends the dataset, then writes the row).
void check_extent(const std::filesystem::path& file, const std::string& name, hid_t dset,
                  const Shape& dims, bool rows = false) {
  Hid ftype(H5Dget_type(dset));
  const std::size_t unit = ftype.valid() ? H5Tget_size(ftype.get()) : 0;
  if (unit == 0) throw_format(file, name, "cannot read the datatype");
  auto bytes = checked_bytes(dims, unit);
  if (bytes && rows && !dims.empty()) bytes = std::max(*bytes, dims[0]);
  const hsize_t row_bytes =
      rows && !dims.empty() ? checked_bytes(Shape(dims.begin() + 1, dims.end()), unit).value_or(0)
                            : 0;
  if (!bytes) throw_format(file, name, "shape " + shape_text(dims) + " overflows (file damaged)");
  Hid dcpl(H5Dget_create_plist(dset));
  if (!dcpl.valid()) throw_format(file, name, with_hdf5("cannot read the storage properties"));
  const H5D_layout_t layout = H5Pget_layout(dcpl.get());
  const hsize_t storage = H5Dget_storage_size(dset);
  if (layout == H5D_COMPACT) {
    if (*bytes > storage)
      throw_format(file, name,
                   "shape " + shape_text(dims) + " needs " + std::to_string(*bytes) +
                       " bytes, the dataset stores " + std::to_string(storage) + " (file damaged)");
    return;
  }
  if (layout == H5D_VIRTUAL) return;  // views of other datasets, which are checked themselves
  hsize_t expansion = 1;
  const int nfilters = layout == H5D_CHUNKED ? H5Pget_nfilters(dcpl.get()) : 0;
  for (int i = 0; i < nfilters; ++i) {
    unsigned flags = 0;
    std::size_t nelmts = 0;
    unsigned config = 0;
    const H5Z_filter_t f = H5Pget_filter2(dcpl.get(), static_cast<unsigned>(i), &flags, &nelmts,
                                          nullptr, 0, nullptr, &config);
    if (f < 0 || changes_size(f)) expansion = kMaxExpansion;
  }
  const hsize_t stored = std::min(storage, file_bytes(file));
  hsize_t allowed = 0;
  if (__builtin_mul_overflow(stored, expansion, &allowed)) allowed = ~hsize_t{0};
  const hsize_t slack = kFillSlack + std::min(row_bytes, ~hsize_t{0} / 2);
  allowed = allowed > ~hsize_t{0} - slack ? ~hsize_t{0} : allowed + slack;
  if (*bytes > allowed) {
    throw_format(file, name,
                 "shape " + shape_text(dims) + " needs " + std::to_string(*bytes) +
                     " bytes, the file stores " + std::to_string(stored) +
                     " for it (file damaged)");
  }
}

// Before reading rows [first, first + count) of a chunked dataset with a filter pipeline: every
// chunk must lie within the file (HDF5 allocates a buffer of the stored size the chunk index
// claims: 4 GiB for a damaged entry), and a chunk that no size-changing filter will expand
// must be stored whole, or HDF5 (1.10) copies a whole chunk out of its shorter buffer (a heap
// overflow on a damaged chunk index or filter pipeline).
void check_chunks(const std::filesystem::path& file, const std::string& name, hid_t dset,
                  const Shape& dims, hsize_t first, hsize_t count) {
  if (dims.empty()) return;
  Hid dcpl(H5Dget_create_plist(dset));
  if (!dcpl.valid() || H5Pget_layout(dcpl.get()) != H5D_CHUNKED) return;
  const int nfilters = H5Pget_nfilters(dcpl.get());
  if (nfilters <= 0) return;
  std::vector<H5Z_filter_t> filters;
  for (int i = 0; i < nfilters; ++i) {
    unsigned flags = 0, config = 0;
    std::size_t nelmts = 0;
    filters.push_back(H5Pget_filter2(dcpl.get(), static_cast<unsigned>(i), &flags, &nelmts, nullptr,
                                     0, nullptr, &config));
  }
  Shape chunk(dims.size());
  if (H5Pget_chunk(dcpl.get(), static_cast<int>(chunk.size()), chunk.data()) !=
      static_cast<int>(chunk.size()))
    throw_format(file, name, with_hdf5("cannot read the chunk shape"));
  Hid ftype(H5Dget_type(dset));
  const auto chunk_bytes = checked_bytes(chunk, H5Tget_size(ftype.get()));
  if (!chunk_bytes) throw_format(file, name, "chunk shape " + shape_text(chunk) + " overflows");
  for (hsize_t c : chunk)
    if (c == 0) throw_format(file, name, "chunk shape " + shape_text(chunk) + " (file damaged)");
  // Every chunk overlapping the rows, in row-major order of the chunk grid.
  Shape lo(dims.size()), hi(dims.size());
  for (std::size_t d = 0; d < dims.size(); ++d) {
    const hsize_t a = d == 0 ? first : 0, b = d == 0 ? first + count : dims[d];
    if (b <= a) return;
    lo[d] = a / chunk[d] * chunk[d];
    hi[d] = b;
  }
  const hsize_t fsize = file_bytes(file);
  Shape at = lo;
  for (;;) {
    unsigned mask = 0;
    haddr_t addr = HADDR_UNDEF;
    hsize_t size = 0;
    if (H5Dget_chunk_info_by_coord(dset, at.data(), &mask, &addr, &size) >= 0 &&
        addr != HADDR_UNDEF && size > 0) {
      if (addr > fsize || size > fsize - addr) {
        throw_format(file, name,
                     "chunk at " + shape_text(at) + " of " + std::to_string(size) + " bytes at " +
                         std::to_string(addr) + " lies beyond the end of the file (file damaged)");
      }
      bool expands = false;
      for (std::size_t i = 0; i < filters.size(); ++i)
        if (!(mask & (1u << i)) && (filters[i] < 0 || changes_size(filters[i]))) expands = true;
      if (!expands && size < *chunk_bytes) {
        throw_format(file, name,
                     "chunk at " + shape_text(at) + " stores " + std::to_string(size) +
                         " bytes of " + std::to_string(*chunk_bytes) + " (file damaged)");
      }
    }
    std::size_t d = dims.size();
    while (d > 0) {
      --d;
      at[d] += chunk[d];
      if (at[d] < hi[d]) break;
      at[d] = lo[d];
      if (d == 0) return;
    }
  }
}

Hid intermediate_lcpl() {
  Hid lcpl(H5Pcreate(H5P_LINK_CREATE));
  H5Pset_create_intermediate_group(lcpl.get(), 1);
  return lcpl;
}

Hid make_space(const Shape& shape) {
  if (shape.empty()) return Hid(H5Screate(H5S_SCALAR));
  return Hid(H5Screate_simple(static_cast<int>(shape.size()), shape.data(), nullptr));
}

Shape space_shape(hid_t space) {
  const int rank = H5Sget_simple_extent_ndims(space);
  if (rank <= 0) return {};
  Shape dims(static_cast<std::size_t>(rank));
  H5Sget_simple_extent_dims(space, dims.data(), nullptr);
  return dims;
}

// Reads a string-class dataset or attribute of n elements into strings.
template <class ReadFn>
std::vector<std::string> read_strings(hid_t file_type, std::size_t n, ReadFn&& read_fn, bool& ok) {
  std::vector<std::string> out;
  ok = false;
  if (H5Tis_variable_str(file_type) > 0) {
    Hid mem(H5Tcopy(H5T_C_S1));
    H5Tset_size(mem.get(), H5T_VARIABLE);
    H5Tset_cset(mem.get(), H5Tget_cset(file_type));
    std::vector<char*> ptrs(n, nullptr);
    if (n > 0 && read_fn(mem.get(), ptrs.data()) < 0) return out;
    for (char* p : ptrs) {
      out.emplace_back(p ? p : "");
      if (p) H5free_memory(p);
    }
  } else {
    const std::size_t size = H5Tget_size(file_type);
    Hid mem(H5Tcopy(file_type));
    std::vector<char> buf(n * size + 1, '\0');
    if (n > 0 && read_fn(mem.get(), buf.data()) < 0) return out;
    for (std::size_t i = 0; i < n; ++i) {
      const char* p = buf.data() + i * size;
      std::size_t len = 0;
      while (len < size && p[len] != '\0') ++len;
      std::string s(p, len);
      if (H5Tget_strpad(file_type) == H5T_STR_SPACEPAD) {
        while (!s.empty() && s.back() == ' ') s.pop_back();
      }
      out.push_back(std::move(s));
    }
  }
  ok = true;
  return out;
}

Hid string_type(std::size_t size, H5T_cset_t cset, H5T_str_t pad) {
  Hid t(H5Tcopy(H5T_C_S1));
  H5Tset_size(t.get(), std::max<std::size_t>(size, 1));
  H5Tset_strpad(t.get(), pad);
  H5Tset_cset(t.get(), cset);
  return t;
}

}  // namespace

std::string hdf5_error_text() {
  std::vector<std::string> descs;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_DOWNWARD, collect_error, &descs);
  if (descs.empty()) return {};
  if (descs.size() == 1 || descs.front() == descs.back()) return descs.front();
  return descs.front() + ": " + descs.back();
}

std::string shape_text(const Shape& s) {
  std::string t = "[";
  for (std::size_t i = 0; i < s.size(); ++i) t += (i ? ", " : "") + std::to_string(s[i]);
  return t + "]";
}

void throw_format(const std::filesystem::path& file, const std::string& object,
                  const std::string& problem) {
  throw FileFormatError(file, object, problem);
}

void throw_write(const std::filesystem::path& file, const std::string& object,
                 const std::string& problem) {
  throw WriteError(file, object.empty() ? problem : "[" + object + "] " + problem);
}

// ---------------------------------------------------------------------------------------------
// H5File

H5File H5File::open(const std::filesystem::path& path, Open mode) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw_format(path, "", "no such file");
  if (!std::filesystem::is_regular_file(path, ec)) throw_format(path, "", "not a regular file");
  QuietErrors quiet;
  unsigned flags = H5F_ACC_RDONLY;
  if (mode == Open::kReadSwmr) flags = H5F_ACC_RDONLY | H5F_ACC_SWMR_READ;
  if (mode == Open::kReadWrite) flags = H5F_ACC_RDWR;
#if H5_VERSION_GE(1, 12, 0)
  const htri_t is_hdf5 = H5Fis_accessible(path.c_str(), H5P_DEFAULT);
#else
  const htri_t is_hdf5 = H5Fis_hdf5(path.c_str());
#endif
  if (is_hdf5 <= 0) throw_format(path, "", "not an HDF5 file");
  Hid fapl(H5Pcreate(H5P_FILE_ACCESS));
  if (mode == Open::kReadSwmr) {
    // A SWMR reader retries a metadata block whose checksum fails, in case it caught the
    // writer mid-flush, sleeping 1, 2, 4, ... ns between tries: HDF5's default of 100 tries
    // never ends on a damaged file. 24 tries wait about 17 ms in all for each block, far
    // longer than a writer's flush of one time-series row takes.
    H5Pset_metadata_read_attempts(fapl.get(), kSwmrReadAttempts);
  }
  Hid f(H5Fopen(path.c_str(), flags, fapl.get()));
  if (!f.valid()) {
    const std::string why = hdf5_error_text();
    if (why.find("unable to lock file") != std::string::npos)
      throw FileUnavailable(
          path, "",
          "cannot open: another process has it open (a reader or a writer; close it, "
          "or read with HDF5_USE_FILE_LOCKING=FALSE) (HDF5: " +
              why + ")");
    if (why.find("Permission denied") != std::string::npos)
      throw FileUnavailable(path, "", "cannot open: permission denied (HDF5: " + why + ")");
    throw_format(path, "",
                 why.empty() ? "cannot open (truncated or damaged)"
                             : "cannot open (truncated or damaged) (HDF5: " + why + ")");
  }
  return H5File(path, std::move(f), mode == Open::kReadWrite);
}

H5File H5File::create(const std::filesystem::path& path, Create layout) {
  QuietErrors quiet;
  Hid fapl(H5Pcreate(H5P_FILE_ACCESS));
  if (layout == Create::kSwmr) {
    H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_LATEST, H5F_LIBVER_LATEST);
  }
  if (layout == Create::kInMemory) {
    H5Pset_fapl_core(fapl.get(), std::size_t{16} << 20, /*backing_store=*/0);
  }
  Hid f(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get()));
  if (!f.valid()) throw_write(path, "", with_hdf5("cannot create file"));
  return H5File(path, std::move(f), true);
}

void H5File::fail_format(const std::string& object, const std::string& problem) const {
  throw_format(path_, object, problem);
}

void H5File::fail_write(const std::string& object, const std::string& problem) const {
  throw_write(path_, object, problem);
}

bool H5File::has(const std::string& object) const {
  QuietErrors quiet;
  if (object.empty() || object == "/") return true;
  std::size_t pos = 0;
  while (pos != std::string::npos) {
    pos = object.find('/', pos + 1);
    const std::string prefix = object.substr(0, pos);
    if (prefix.empty() || prefix == "/") continue;
    if (H5Lexists(file_.get(), prefix.c_str(), H5P_DEFAULT) <= 0) return false;
  }
  // A dangling soft link exists as a link but not as an object.
  return H5Oexists_by_name(file_.get(), object.c_str(), H5P_DEFAULT) > 0;
}

Hid H5File::group(const std::string& object) const {
  QuietErrors quiet;
  if (!has(object)) fail_format(object, "missing group");
  Hid g(H5Gopen2(file_.get(), object.c_str(), H5P_DEFAULT));
  if (!g.valid()) fail_format(object, "not a group");
  return g;
}

std::vector<std::string> H5File::children(const std::string& object) const {
  Hid g = group(object);
  H5G_info_t info{};
  if (H5Gget_info(g.get(), &info) < 0) fail_format(object, with_hdf5("cannot list group"));
  std::vector<std::string> names;
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    const ssize_t len =
        H5Lget_name_by_idx(g.get(), ".", H5_INDEX_NAME, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
    if (len < 0) fail_format(object, with_hdf5("cannot list group"));
    std::string name(static_cast<std::size_t>(len) + 1, '\0');
    H5Lget_name_by_idx(g.get(), ".", H5_INDEX_NAME, H5_ITER_INC, i, name.data(), name.size(),
                       H5P_DEFAULT);
    name.resize(static_cast<std::size_t>(len));
    names.push_back(std::move(name));
  }
  return names;
}

Hid H5File::dataset(const std::string& object) const {
  QuietErrors quiet;
  if (!has(object)) fail_format(object, "missing dataset");
  Hid d(H5Dopen2(file_.get(), object.c_str(), H5P_DEFAULT));
  if (!d.valid()) fail_format(object, with_hdf5("not a readable dataset"));
  return d;
}

Shape H5File::shape(hid_t dset, const std::string& name) const {
  Hid space(H5Dget_space(dset));
  if (!space.valid()) fail_format(name, with_hdf5("cannot read the dataspace"));
  if (H5Sget_simple_extent_type(space.get()) == H5S_NULL) fail_format(name, "empty dataspace");
  return space_shape(space.get());
}

Shape H5File::shape(const std::string& dataset_name) const {
  Hid d = dataset(dataset_name);
  return shape(d.get(), dataset_name);
}

void H5File::check_type(const std::string& object, hid_t file_type, hid_t mem_type,
                        bool exact) const {
  if (file_type < 0) fail_format(object, with_hdf5("cannot read the datatype"));
  const bool ok =
      exact ? H5Tequal(file_type, mem_type) > 0 : H5Tget_class(file_type) == H5Tget_class(mem_type);
  if (!ok) {
    fail_format(object, "stored as " + type_text(file_type) + ", expected " + type_text(mem_type));
  }
}

void H5File::read_raw(const std::string& object, hid_t dset, hid_t mem_type, void* buf) const {
  if (H5Dread(dset, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf) < 0) {
    fail_format(object, with_hdf5("cannot read data (file damaged?)"));
  }
}

template <class T>
std::vector<T> H5File::read(const std::string& name, Shape* shape_out, bool exact) const {
  QuietErrors quiet;
  Hid d = dataset(name);
  Hid ftype(H5Dget_type(d.get()));
  check_type(name, ftype.get(), native_type<T>(), exact);
  const Shape s = shape(d.get(), name);
  check_extent(path_, name, d.get(), s);
  if (elements(s) > 0) check_chunks(path_, name, d.get(), s, 0, s.empty() ? 1 : s[0]);
  std::vector<T> out(elements(s));
  if (!out.empty()) read_raw(name, d.get(), native_type<T>(), out.data());
  if (shape_out) *shape_out = s;
  return out;
}

template <class T>
std::vector<T> H5File::read_1d(const std::string& name, std::int64_t n, bool exact) const {
  // The shape first: what another dataset implies (the particle count) bounds what is read.
  const Shape s = shape(name);
  if (s.size() != 1 || (n >= 0 && s[0] != static_cast<hsize_t>(n))) {
    fail_format(name, "shape " + shape_text(s) + ", expected [" +
                          (n >= 0 ? std::to_string(n) : std::string("n")) + "]");
  }
  Shape read_shape;
  std::vector<T> v = read<T>(name, &read_shape, exact);
  if (read_shape != s) fail_format(name, "shape changed while reading");
  return v;
}

template <class T>
T H5File::read_scalar(const std::string& name, bool exact) const {
  Shape s;
  std::vector<T> v = read<T>(name, &s, exact);
  if (v.size() != 1) fail_format(name, "shape " + shape_text(s) + ", expected a scalar");
  return v[0];
}

std::string H5File::read_string(const std::string& name) const {
  QuietErrors quiet;
  Hid d = dataset(name);
  Hid ftype(H5Dget_type(d.get()));
  if (H5Tget_class(ftype.get()) != H5T_STRING) {
    fail_format(name, "stored as " + type_text(ftype.get()) + ", expected a string");
  }
  const Shape s = shape(d.get(), name);
  if (elements(s) != 1) fail_format(name, "shape " + shape_text(s) + ", expected one string");
  check_extent(path_, name, d.get(), s);
  bool ok = false;
  auto v = read_strings(
      ftype.get(), 1,
      [&](hid_t mem, void* buf) {
        return H5Dread(d.get(), mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf);
      },
      ok);
  if (!ok) fail_format(name, with_hdf5("cannot read string"));
  return v.front();
}

// An attribute's data lives in its object header: it cannot be larger than the file.
void H5File::check_attribute_size(const std::string& where, hssize_t n, hid_t file_type) const {
  const std::size_t unit =
      H5Tis_variable_str(file_type) > 0 ? sizeof(char*) : H5Tget_size(file_type);
  hsize_t bytes = 0;
  if (n < 0 || unit == 0 ||
      __builtin_mul_overflow(static_cast<hsize_t>(n), static_cast<hsize_t>(unit), &bytes) ||
      bytes > file_bytes(path_) + kFillSlack) {
    fail_format(where, std::to_string(n) + " values of " + std::to_string(unit) +
                           " bytes, more than the file holds (file damaged)");
  }
}

bool H5File::has_attribute(const std::string& object, const std::string& name) const {
  QuietErrors quiet;
  return has(object) &&
         H5Aexists_by_name(file_.get(), object.c_str(), name.c_str(), H5P_DEFAULT) > 0;
}

template <class T>
std::vector<T> H5File::read_attribute(const std::string& object, const std::string& name) const {
  QuietErrors quiet;
  const std::string where = object + "@" + name;
  if (!has_attribute(object, name)) fail_format(where, "missing attribute");
  Hid a(H5Aopen_by_name(file_.get(), object.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT));
  if (!a.valid()) fail_format(where, with_hdf5("cannot open attribute"));
  Hid ftype(H5Aget_type(a.get()));
  check_type(where, ftype.get(), native_type<T>(), false);
  Hid space(H5Aget_space(a.get()));
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  check_attribute_size(where, n, ftype.get());
  std::vector<T> out(n > 0 ? static_cast<std::size_t>(n) : 0);
  if (!out.empty() && H5Aread(a.get(), native_type<T>(), out.data()) < 0) {
    fail_format(where, with_hdf5("cannot read attribute"));
  }
  return out;
}

std::vector<std::string> H5File::read_string_attribute(const std::string& object,
                                                       const std::string& name) const {
  QuietErrors quiet;
  const std::string where = object + "@" + name;
  if (!has_attribute(object, name)) fail_format(where, "missing attribute");
  Hid a(H5Aopen_by_name(file_.get(), object.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT));
  if (!a.valid()) fail_format(where, with_hdf5("cannot open attribute"));
  Hid ftype(H5Aget_type(a.get()));
  if (H5Tget_class(ftype.get()) != H5T_STRING) {
    fail_format(where, "stored as " + type_text(ftype.get()) + ", expected a string");
  }
  Hid space(H5Aget_space(a.get()));
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  check_attribute_size(where, n, ftype.get());
  bool ok = false;
  auto v = read_strings(
      ftype.get(), n > 0 ? static_cast<std::size_t>(n) : 0,
      [&](hid_t mem, void* buf) { return H5Aread(a.get(), mem, buf); }, ok);
  if (!ok) fail_format(where, with_hdf5("cannot read attribute"));
  return v;
}

std::string H5File::read_string_attribute1(const std::string& object,
                                           const std::string& name) const {
  auto v = read_string_attribute(object, name);
  if (v.empty()) fail_format(object + "@" + name, "no value");
  return std::move(v.front());
}

void H5File::make_group(const std::string& object) {
  QuietErrors quiet;
  if (has(object)) return;
  Hid lcpl = intermediate_lcpl();
  Hid g(H5Gcreate2(file_.get(), object.c_str(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT));
  if (!g.valid()) fail_write(object, with_hdf5("cannot create group"));
}

void H5File::write_raw(const std::string& name, hid_t mem_type, const void* data,
                       const Shape& shape, const DatasetOptions& opt) {
  QuietErrors quiet;
  const hsize_t n = elements(shape);
  Hid space = make_space(shape);
  Hid dcpl(H5Pcreate(H5P_DATASET_CREATE));
  if (opt.chunk_elements > 0 && !shape.empty() && n > 0) {
    Shape chunk = shape;
    chunk[0] = std::min(chunk[0], opt.chunk_elements);
    H5Pset_chunk(dcpl.get(), static_cast<int>(chunk.size()), chunk.data());
    if (opt.deflate > 0) {
      H5Pset_shuffle(dcpl.get());
      H5Pset_deflate(dcpl.get(), static_cast<unsigned>(opt.deflate));
    }
    if (opt.checksum) H5Pset_fletcher32(dcpl.get());
  }
  Hid lcpl = intermediate_lcpl();
  Hid d(H5Dcreate2(file_.get(), name.c_str(), mem_type, space.get(), lcpl.get(), dcpl.get(),
                   H5P_DEFAULT));
  if (!d.valid()) fail_write(name, with_hdf5("cannot create dataset"));
  if (n > 0 && H5Dwrite(d.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0) {
    fail_write(name, with_hdf5("cannot write dataset"));
  }
  if (H5Dclose(d.release()) < 0) fail_write(name, with_hdf5("cannot close dataset"));
}

template <class T>
void H5File::write(const std::string& name, std::span<const T> data, const Shape& shape,
                   const DatasetOptions& opt) {
  if (elements(shape) != data.size()) {
    fail_write(name, "internal: " + std::to_string(data.size()) + " values for shape " +
                         shape_text(shape));
  }
  write_raw(name, native_type<T>(), data.data(), shape, opt);
}

void H5File::write_string(const std::string& name, const std::string& text) {
  QuietErrors quiet;
  Hid type = string_type(text.size(), H5T_CSET_UTF8, H5T_STR_NULLPAD);
  Hid space(H5Screate(H5S_SCALAR));
  Hid lcpl = intermediate_lcpl();
  Hid d(H5Dcreate2(file_.get(), name.c_str(), type.get(), space.get(), lcpl.get(), H5P_DEFAULT,
                   H5P_DEFAULT));
  if (!d.valid()) fail_write(name, with_hdf5("cannot create dataset"));
  std::string buf = text;
  buf.resize(std::max<std::size_t>(text.size(), 1), '\0');
  if (H5Dwrite(d.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()) < 0) {
    fail_write(name, with_hdf5("cannot write dataset"));
  }
  if (H5Dclose(d.release()) < 0) fail_write(name, with_hdf5("cannot close dataset"));
}

void H5File::write_attribute_raw(const std::string& object, const std::string& name, hid_t type,
                                 const void* data, const Shape& shape) {
  QuietErrors quiet;
  const std::string where = object + "@" + name;
  if (H5Aexists_by_name(file_.get(), object.c_str(), name.c_str(), H5P_DEFAULT) > 0) {
    H5Adelete_by_name(file_.get(), object.c_str(), name.c_str(), H5P_DEFAULT);
  }
  Hid space = make_space(shape);
  Hid a(H5Acreate_by_name(file_.get(), object.c_str(), name.c_str(), type, space.get(), H5P_DEFAULT,
                          H5P_DEFAULT, H5P_DEFAULT));
  if (!a.valid()) fail_write(where, with_hdf5("cannot create attribute"));
  if (H5Awrite(a.get(), type, data) < 0) fail_write(where, with_hdf5("cannot write attribute"));
}

template <class T>
void H5File::write_attribute(const std::string& object, const std::string& name,
                             std::span<const T> values, bool scalar) {
  const Shape shape = scalar ? Shape{} : Shape{values.size()};
  write_attribute_raw(object, name, native_type<T>(), values.data(), shape);
}

void H5File::write_string_attribute(const std::string& object, const std::string& name,
                                    const std::vector<std::string>& values, bool scalar) {
  std::size_t size = 1;
  for (const auto& v : values) size = std::max(size, v.size() + 1);
  Hid type = string_type(size, H5T_CSET_ASCII, H5T_STR_NULLTERM);
  std::vector<char> buf(values.size() * size, '\0');
  for (std::size_t i = 0; i < values.size(); ++i) {
    std::memcpy(buf.data() + i * size, values[i].data(), values[i].size());
  }
  const Shape shape = scalar ? Shape{} : Shape{values.size()};
  write_attribute_raw(object, name, type.get(), buf.data(), shape);
}

void H5File::hard_link(const std::string& target, const std::string& link) {
  QuietErrors quiet;
  Hid lcpl = intermediate_lcpl();
  if (H5Lcreate_hard(file_.get(), target.c_str(), file_.get(), link.c_str(), lcpl.get(),
                     H5P_DEFAULT) < 0) {
    fail_write(link, with_hdf5("cannot link to " + target));
  }
}

void H5File::make_row_view(const std::string& view, const std::string& source, hid_t type,
                           hsize_t row, const Shape& row_shape) {
  QuietErrors quiet;
  Hid vspace = make_space(row_shape);
  Shape src_dims{row + 1}, src_max{H5S_UNLIMITED}, start{row}, count{1};
  for (hsize_t d : row_shape) {
    src_dims.push_back(d);
    src_max.push_back(d);
    start.push_back(0);
    count.push_back(d);
  }
  Hid sspace(H5Screate_simple(static_cast<int>(src_dims.size()), src_dims.data(), src_max.data()));
  H5Sselect_hyperslab(sspace.get(), H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr);
  Hid dcpl(H5Pcreate(H5P_DATASET_CREATE));
  if (H5Pset_virtual(dcpl.get(), vspace.get(), ".", source.c_str(), sspace.get()) < 0) {
    fail_write(view, with_hdf5("cannot map a view of " + source));
  }
  Hid lcpl = intermediate_lcpl();
  Hid d(H5Dcreate2(file_.get(), view.c_str(), type, vspace.get(), lcpl.get(), dcpl.get(),
                   H5P_DEFAULT));
  if (!d.valid()) fail_write(view, with_hdf5("cannot create view of " + source));
}

void H5File::unlink(const std::string& object) {
  QuietErrors quiet;
  if (has(object) && H5Ldelete(file_.get(), object.c_str(), H5P_DEFAULT) < 0) {
    fail_write(object, with_hdf5("cannot remove"));
  }
}

void H5File::flush() {
  QuietErrors quiet;
  if (H5Fflush(file_.get(), H5F_SCOPE_GLOBAL) < 0) fail_write("", with_hdf5("flush failed"));
}

void H5File::sync() {
  flush();
  QuietErrors quiet;
  // Only the POSIX (sec2) driver's handle is a file descriptor (HDF5_DRIVER may choose another,
  // and in-memory files have none).
  const hid_t fapl = H5Fget_access_plist(file_.get());
  const bool sec2 = fapl >= 0 && H5Pget_driver(fapl) == H5FD_SEC2;
  if (fapl >= 0) H5Pclose(fapl);
  if (!sec2) return;
  void* handle = nullptr;
  if (H5Fget_vfd_handle(file_.get(), H5P_DEFAULT, &handle) < 0 || handle == nullptr)
    fail_write("", with_hdf5("no file descriptor to fsync"));
  if (::fsync(*static_cast<int*>(handle)) != 0)  // the sec2 driver's handle is its fd
    fail_write("", std::string("fsync failed: ") + std::strerror(errno));
}

void H5File::close() {
  QuietErrors quiet;
  if (!file_.valid()) return;
  if (H5Fclose(file_.release()) < 0) fail_write("", with_hdf5("close failed"));
}

std::vector<char> H5File::image() {
  QuietErrors quiet;
  flush();
  const ssize_t size = H5Fget_file_image(file_.get(), nullptr, 0);
  if (size < 0) fail_write("", with_hdf5("cannot take the file image"));
  std::vector<char> bytes(static_cast<std::size_t>(size));
  if (H5Fget_file_image(file_.get(), bytes.data(), bytes.size()) != size) {
    fail_write("", with_hdf5("cannot take the file image"));
  }
  return bytes;
}

// ---------------------------------------------------------------------------------------------
// Appendable

Appendable Appendable::create(H5File& file, const std::string& name, hid_t file_type,
                              const Shape& row_shape, hsize_t chunk_rows, int deflate,
                              hsize_t max_row_chunk) {
  QuietErrors quiet;
  Shape dims{0}, maxdims{H5S_UNLIMITED}, chunk{std::max<hsize_t>(chunk_rows, 1)};
  for (std::size_t i = 0; i < row_shape.size(); ++i) {
    dims.push_back(row_shape[i]);
    // A zero-length axis cannot be chunked unless it may grow; it never will, but HDF5 wants
    // chunk sizes of at least one.
    maxdims.push_back(row_shape[i] == 0 ? H5S_UNLIMITED : row_shape[i]);
    hsize_t c = std::max<hsize_t>(row_shape[i], 1);
    if (i == 0) c = std::min(c, max_row_chunk);
    chunk.push_back(c);
  }
  Hid space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), maxdims.data()));
  Hid dcpl(H5Pcreate(H5P_DATASET_CREATE));
  H5Pset_chunk(dcpl.get(), static_cast<int>(chunk.size()), chunk.data());
  if (deflate > 0) {
    H5Pset_shuffle(dcpl.get());
    H5Pset_deflate(dcpl.get(), static_cast<unsigned>(deflate));
  }
  Hid lcpl = intermediate_lcpl();
  Appendable a;
  a.file_ = file.path();
  a.name_ = name;
  a.row_ = row_shape;
  a.dset_ = Hid(H5Dcreate2(file.id(), name.c_str(), file_type, space.get(), lcpl.get(), dcpl.get(),
                           H5P_DEFAULT));
  if (!a.dset_.valid()) throw_write(file.path(), name, with_hdf5("cannot create dataset"));
  return a;
}

Appendable Appendable::open(const H5File& file, const std::string& name, const Shape& row_shape,
                            bool check_row_shape) {
  QuietErrors quiet;
  Appendable a;
  a.file_ = file.path();
  a.name_ = name;
  a.dset_ = file.dataset(name);
  const Shape s = file.shape(a.dset_.get(), name);
  if (s.empty()) file.fail_format(name, "a scalar, expected a time series");
  a.row_.assign(s.begin() + 1, s.end());
  if (check_row_shape && a.row_ != row_shape) {
    Shape want{0};
    want.insert(want.end(), row_shape.begin(), row_shape.end());
    file.fail_format(name, "shape " + shape_text(s) + ", expected " + shape_text(want) +
                               " (any number of rows)");
  }
  // Rows count as a byte at least: readers allocate per row (steps, times) even when the
  // rows themselves are empty.
  check_extent(file.path(), name, a.dset_.get(), s, true);
  a.rows_ = s[0];
  return a;
}

hsize_t Appendable::row_elements() const {
  return elements(row_);
}

void Appendable::append_raw(hid_t mem_type, const void* row) {
  QuietErrors quiet;
  Shape dims{rows_ + 1};
  dims.insert(dims.end(), row_.begin(), row_.end());
  if (H5Dset_extent(dset_.get(), dims.data()) < 0) {
    throw_write(file_, name_, with_hdf5("cannot extend dataset"));
  }
  if (row_elements() > 0) {
    Hid fspace(H5Dget_space(dset_.get()));
    Shape start(dims.size(), 0), count = dims;
    start[0] = rows_;
    count[0] = 1;
    H5Sselect_hyperslab(fspace.get(), H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr);
    Hid mspace(H5Screate_simple(static_cast<int>(count.size()), count.data(), nullptr));
    if (H5Dwrite(dset_.get(), mem_type, mspace.get(), fspace.get(), H5P_DEFAULT, row) < 0) {
      throw_write(file_, name_, with_hdf5("cannot write row " + std::to_string(rows_)));
    }
  }
  ++rows_;
}

void Appendable::resize(hsize_t rows) {
  QuietErrors quiet;
  Shape dims{rows};
  dims.insert(dims.end(), row_.begin(), row_.end());
  if (H5Dset_extent(dset_.get(), dims.data()) < 0) {
    throw_write(file_, name_, with_hdf5("cannot resize dataset"));
  }
  rows_ = rows;
}

bool Appendable::row_stored(hsize_t row) const {
  QuietErrors quiet;
  if (row >= rows_) return false;
  Hid plist(H5Dget_create_plist(dset_.get()));
  Shape chunk(row_.size() + 1, 1);
  if (!plist.valid() || H5Pget_layout(plist.get()) != H5D_CHUNKED ||
      H5Pget_chunk(plist.get(), static_cast<int>(chunk.size()), chunk.data()) < 0)
    return true;  // contiguous or compact: stored with the dataset
  // Every chunk across the row (a huge row is split along its first axis).
  Shape offset(chunk.size(), 0);
  offset[0] = row / chunk[0] * chunk[0];
  const hsize_t across = row_.empty() ? 1 : (row_[0] + chunk[1] - 1) / chunk[1];
  for (hsize_t c = 0; c < across; ++c) {
    if (!row_.empty()) offset[1] = c * chunk[1];
    unsigned mask = 0;
    haddr_t addr = HADDR_UNDEF;
    hsize_t size = 0;
    if (H5Dget_chunk_info_by_coord(dset_.get(), offset.data(), &mask, &addr, &size) < 0 ||
        addr == HADDR_UNDEF)
      return false;
    std::error_code ec;
    const auto bytes = std::filesystem::file_size(file_, ec);
    if (!ec && addr + size > bytes) return false;  // indexed, never written
  }
  return true;
}

void Appendable::refresh() {
  QuietErrors quiet;
  if (H5Drefresh(dset_.get()) < 0) throw_format(file_, name_, with_hdf5("cannot refresh"));
  Hid space(H5Dget_space(dset_.get()));
  const Shape s = space_shape(space.get());
  if (s.size() != row_.size() + 1 || !std::equal(row_.begin(), row_.end(), s.begin() + 1))
    throw_format(file_, name_, "shape " + shape_text(s) + " changed (file damaged?)");
  check_extent(file_, name_, dset_.get(), s, true);
  rows_ = s[0];
}

void Appendable::read_raw(hid_t mem_type, hsize_t first, hsize_t count, void* buf) const {
  QuietErrors quiet;
  if (first + count > rows_) {
    throw_format(file_, name_,
                 "rows " + std::to_string(first) + ".." + std::to_string(first + count) +
                     " beyond " + std::to_string(rows_));
  }
  if (count == 0 || row_elements() == 0) return;
  // The buffer is sized from the row shape taken at open: the dataspace must still have it.
  {
    Hid space(H5Dget_space(dset_.get()));
    const Shape s = space_shape(space.get());
    if (s.size() != row_.size() + 1 || s[0] < first + count ||
        !std::equal(row_.begin(), row_.end(), s.begin() + 1)) {
      Shape want{rows_};
      want.insert(want.end(), row_.begin(), row_.end());
      throw_format(
          file_, name_,
          "shape " + shape_text(s) + ", expected " + shape_text(want) + " (file damaged?)");
    }
    check_chunks(file_, name_, dset_.get(), s, first, count);
  }
  Hid ftype(H5Dget_type(dset_.get()));
  if (H5Tget_class(ftype.get()) != H5Tget_class(mem_type)) {
    throw_format(file_, name_,
                 "stored as " + type_text(ftype.get()) + ", expected " + type_text(mem_type));
  }
  Hid fspace(H5Dget_space(dset_.get()));
  Shape start(row_.size() + 1, 0), cnt{count};
  start[0] = first;
  cnt.insert(cnt.end(), row_.begin(), row_.end());
  H5Sselect_hyperslab(fspace.get(), H5S_SELECT_SET, start.data(), nullptr, cnt.data(), nullptr);
  Hid mspace(H5Screate_simple(static_cast<int>(cnt.size()), cnt.data(), nullptr));
  if (H5Dread(dset_.get(), mem_type, mspace.get(), fspace.get(), H5P_DEFAULT, buf) < 0) {
    throw_format(file_, name_, with_hdf5("cannot read data (file damaged?)"));
  }
}

template <class T>
std::vector<T> Appendable::read_rows(hsize_t first, hsize_t count) const {
  std::vector<T> out(count * row_elements());
  read_raw(native_type<T>(), first, count, out.data());
  return out;
}

template <class T>
std::vector<T> Appendable::read_all() const {
  return read_rows<T>(0, rows_);
}

#define GRANCYL_IO_INSTANTIATE(T)                                                                  \
  template std::vector<T> H5File::read<T>(const std::string&, Shape*, bool) const;                 \
  template std::vector<T> H5File::read_1d<T>(const std::string&, std::int64_t, bool) const;        \
  template T H5File::read_scalar<T>(const std::string&, bool) const;                               \
  template std::vector<T> H5File::read_attribute<T>(const std::string&, const std::string&) const; \
  template void H5File::write<T>(const std::string&, std::span<const T>, const Shape&,             \
                                 const DatasetOptions&);                                           \
  template void H5File::write_attribute<T>(const std::string&, const std::string&,                 \
                                           std::span<const T>, bool);                              \
  template std::vector<T> Appendable::read_all<T>() const;                                         \
  template std::vector<T> Appendable::read_rows<T>(hsize_t, hsize_t) const;

GRANCYL_IO_INSTANTIATE(double)
GRANCYL_IO_INSTANTIATE(float)
GRANCYL_IO_INSTANTIATE(std::int64_t)
GRANCYL_IO_INSTANTIATE(std::int32_t)
GRANCYL_IO_INSTANTIATE(std::uint32_t)
GRANCYL_IO_INSTANTIATE(std::uint8_t)
#undef GRANCYL_IO_INSTANTIATE

}  // namespace grancyl::io::detail
