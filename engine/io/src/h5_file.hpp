// Thin RAII layer over the HDF5 C API used by every grancyl file. It turns each failing HDF5
// call into FileFormatError (reading) or WriteError (writing) with the file, the object and
// the innermost message of HDF5's error stack, and keeps HDF5 from printing that stack.
#pragma once

#include <hdf5.h>

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "grancyl/io/errors.hpp"

namespace grancyl::io::detail {

// Owns one HDF5 identifier of any kind (file, group, dataset, space, type, plist, attribute).
class Hid {
 public:
  Hid() = default;
  explicit Hid(hid_t id) : id_(id) {}
  ~Hid() { reset(); }
  Hid(Hid&& o) noexcept : id_(std::exchange(o.id_, H5I_INVALID_HID)) {}
  Hid& operator=(Hid&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = std::exchange(o.id_, H5I_INVALID_HID);
    }
    return *this;
  }
  Hid(const Hid&) = delete;
  Hid& operator=(const Hid&) = delete;

  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  void reset();
  hid_t release() { return std::exchange(id_, H5I_INVALID_HID); }

 private:
  hid_t id_ = H5I_INVALID_HID;
};

// Turns HDF5's automatic error printing off for the current thread while alive (the library
// is thread-safe, the setting per thread) and restores what was there before.
class QuietErrors {
 public:
  QuietErrors();
  ~QuietErrors();
  QuietErrors(const QuietErrors&) = delete;
  QuietErrors& operator=(const QuietErrors&) = delete;

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

// The outermost and innermost descriptions on the current thread's error stack, or "".
std::string hdf5_error_text();

template <class T>
hid_t native_type() {
  if constexpr (std::is_same_v<T, double>)
    return H5T_NATIVE_DOUBLE;
  else if constexpr (std::is_same_v<T, float>)
    return H5T_NATIVE_FLOAT;
  else if constexpr (std::is_same_v<T, std::int64_t>)
    return H5T_NATIVE_INT64;
  else if constexpr (std::is_same_v<T, std::int32_t>)
    return H5T_NATIVE_INT32;
  else if constexpr (std::is_same_v<T, std::uint32_t>)
    return H5T_NATIVE_UINT32;
  else if constexpr (std::is_same_v<T, std::uint8_t>)
    return H5T_NATIVE_UINT8;
  else
    static_assert(sizeof(T) == 0, "no HDF5 type for this element type");
}

using Shape = std::vector<hsize_t>;
std::string shape_text(const Shape& s);  // "[3, 4]"

struct DatasetOptions {
  hsize_t chunk_elements = 0;  // 0: contiguous; else chunk along the first axis
  int deflate = 0;             // 0: no compression; 1..9 gzip level (with shuffle)
  bool checksum = false;       // Fletcher-32 per chunk (needs chunking)
};

enum class Open { kRead, kReadSwmr, kReadWrite };
// kSwmr: latest format, needed for SWMR writing. kInMemory: the file lives in memory until
// image() copies it out, so no disk error can reach HDF5 (a failed H5Fclose leaves the
// library in a state that crashes at exit).
enum class Create { kDefault, kSwmr, kInMemory };

// One open HDF5 file and the path it came from (for messages).
class H5File {
 public:
  static H5File open(const std::filesystem::path& path, Open mode);
  static H5File create(const std::filesystem::path& path, Create layout = Create::kDefault);

  const std::filesystem::path& path() const { return path_; }
  // The file was renamed while open (written as "x.tmp", then moved to "x"): name the new path
  // in messages from now on.
  void moved_to(std::filesystem::path p) { path_ = std::move(p); }
  hid_t id() const { return file_.get(); }
  bool writable() const { return writable_; }

  [[noreturn]] void fail_format(const std::string& object, const std::string& problem) const;
  [[noreturn]] void fail_write(const std::string& object, const std::string& problem) const;

  // --- reading ---------------------------------------------------------------------------
  bool has(const std::string& object) const;  // every component of the path exists
  Hid group(const std::string& object) const;
  std::vector<std::string> children(const std::string& group) const;  // link names, by name
  Hid dataset(const std::string& object) const;
  Shape shape(const std::string& dataset) const;
  Shape shape(hid_t dataset, const std::string& name) const;
  // Reads a whole dataset. exact: the stored type must be the native type itself (bitwise
  // data); otherwise any type of the same class is converted.
  template <class T>
  std::vector<T> read(const std::string& dataset, Shape* shape_out = nullptr,
                      bool exact = false) const;
  // Reads a 1-d dataset of exactly n elements (n < 0: any length).
  template <class T>
  std::vector<T> read_1d(const std::string& dataset, std::int64_t n, bool exact = false) const;
  template <class T>
  T read_scalar(const std::string& dataset, bool exact = false) const;
  std::string read_string(const std::string& dataset) const;

  bool has_attribute(const std::string& object, const std::string& name) const;
  template <class T>
  std::vector<T> read_attribute(const std::string& object, const std::string& name) const;
  std::vector<std::string> read_string_attribute(const std::string& object,
                                                 const std::string& name) const;
  // The first (usually only) value of a string attribute; FileFormatError if it has none.
  std::string read_string_attribute1(const std::string& object, const std::string& name) const;

  // --- writing ---------------------------------------------------------------------------
  void make_group(const std::string& object);  // with missing parents
  template <class T>
  void write(const std::string& dataset, std::span<const T> data, const Shape& shape,
             const DatasetOptions& opt = {});
  template <class T>
  void write_scalar(const std::string& dataset, T value) {
    write<T>(dataset, std::span<const T>(&value, 1), Shape{});
  }
  void write_string(const std::string& dataset, const std::string& text);
  template <class T>
  void write_attribute(const std::string& object, const std::string& name,
                       std::span<const T> values, bool scalar = false);
  void write_string_attribute(const std::string& object, const std::string& name,
                              const std::vector<std::string>& values, bool scalar = false);
  void hard_link(const std::string& target, const std::string& link);
  // A virtual dataset `view` (shape row_shape) showing row `row` of `source`, an extendible
  // dataset in this file: one frame addressable by a plain path, data not copied.
  void make_row_view(const std::string& view, const std::string& source, hid_t type, hsize_t row,
                     const Shape& row_shape);
  void unlink(const std::string& object);  // nothing if absent
  void flush();
  // flush(), then fsync the file itself (its own descriptor: the name may have been renamed
  // over since it was opened), so what is written survives a power loss.
  void sync();
  void close();               // checked close; the object is unusable afterwards
  std::vector<char> image();  // the bytes of a kInMemory file

 private:
  H5File(std::filesystem::path p, Hid f, bool w)
      : path_(std::move(p)), file_(std::move(f)), writable_(w) {}
  void read_raw(const std::string& object, hid_t dset, hid_t mem_type, void* buf) const;
  void check_type(const std::string& object, hid_t file_type, hid_t mem_type, bool exact) const;
  void check_attribute_size(const std::string& where, hssize_t n, hid_t file_type) const;
  void write_raw(const std::string& dataset, hid_t mem_type, const void* data, const Shape& shape,
                 const DatasetOptions& opt);
  void write_attribute_raw(const std::string& object, const std::string& name, hid_t type,
                           const void* data, const Shape& shape);

  std::filesystem::path path_;
  Hid file_;
  bool writable_ = false;
};

// A dataset with an unlimited first axis that grows by one row per append: the layout of
// every time series. Row shape is everything after the first axis.
class Appendable {
 public:
  Appendable() = default;
  // Creates the dataset (chunked: chunk_rows rows, the row itself split at max_row_chunk
  // elements along its first axis so huge rows still make moderate chunks).
  static Appendable create(H5File& file, const std::string& name, hid_t file_type,
                           const Shape& row_shape, hsize_t chunk_rows, int deflate,
                           hsize_t max_row_chunk = 1u << 16);
  // Opens an existing one and checks its row shape (empty row_shape_check: accept any).
  static Appendable open(const H5File& file, const std::string& name, const Shape& row_shape,
                         bool check_row_shape = true);

  hsize_t rows() const { return rows_; }
  const Shape& row_shape() const { return row_; }
  void moved_to(std::filesystem::path p) { file_ = std::move(p); }  // see H5File::moved_to
  hid_t id() const { return dset_.get(); }
  template <class T>
  void append(const T* row) {
    append_raw(native_type<T>(), row);
  }
  void resize(hsize_t rows);  // shrink (resume) or grow
  void refresh();             // SWMR reader: pick up rows the writer added
  template <class T>
  std::vector<T> read_all() const;
  template <class T>
  std::vector<T> read_rows(hsize_t first, hsize_t count) const;
  // Whether the chunks holding `row` are in the file. A writer killed mid-flush can leave the
  // extent grown with a chunk never indexed: that row then reads as the fill value, no error.
  bool row_stored(hsize_t row) const;

 private:
  void append_raw(hid_t mem_type, const void* row);
  void read_raw(hid_t mem_type, hsize_t first, hsize_t count, void* buf) const;
  hsize_t row_elements() const;

  std::filesystem::path file_;
  std::string name_;
  Hid dset_;
  Shape row_;
  hsize_t rows_ = 0;
};

[[noreturn]] void throw_format(const std::filesystem::path& file, const std::string& object,
                               const std::string& problem);
[[noreturn]] void throw_write(const std::filesystem::path& file, const std::string& object,
                              const std::string& problem);

}  // namespace grancyl::io::detail
