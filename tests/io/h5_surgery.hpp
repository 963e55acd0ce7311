// Deliberate damage to HDF5 files for the robustness tests (raw C API, no grancyl code).
#pragma once

#include <hdf5.h>

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

namespace grancyl::iotest {

class Rw {
 public:
  explicit Rw(const std::filesystem::path& p)
      : id_(H5Fopen(p.c_str(), H5F_ACC_RDWR, H5P_DEFAULT)) {}
  ~Rw() {
    if (id_ >= 0) H5Fclose(id_);
  }
  hid_t id() const { return id_; }

 private:
  hid_t id_;
};

inline void set_int_attribute(const std::filesystem::path& p, const char* obj, const char* name,
                              int value) {
  Rw f(p);
  hid_t a = H5Aopen_by_name(f.id(), obj, name, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, H5T_NATIVE_INT, &value);
  H5Aclose(a);
}

inline void delete_attribute(const std::filesystem::path& p, const char* obj, const char* name) {
  Rw f(p);
  H5Adelete_by_name(f.id(), obj, name, H5P_DEFAULT);
}

inline void delete_link(const std::filesystem::path& p, const char* path) {
  Rw f(p);
  H5Ldelete(f.id(), path, H5P_DEFAULT);
}

// Replaces a dataset by a double dataset of another shape.
inline void reshape_dataset(const std::filesystem::path& p, const char* path,
                            std::vector<hsize_t> dims) {
  Rw f(p);
  H5Ldelete(f.id(), path, H5P_DEFAULT);
  hid_t space = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
  hid_t d =
      H5Dcreate2(f.id(), path, H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  hsize_t n = 1;
  for (hsize_t x : dims) n *= x;
  std::vector<double> zeros(n, 0.0);
  H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, zeros.data());
  H5Dclose(d);
  H5Sclose(space);
}

// Lengthens a chunked, extendible 1-D or N-D dataset by `extra` rows (zero-filled), as a
// writer killed between appending one element of a frame and the next leaves it.
inline void extend_rows(const std::filesystem::path& p, const char* path, hsize_t extra) {
  Rw f(p);
  hid_t d = H5Dopen2(f.id(), path, H5P_DEFAULT);
  hid_t space = H5Dget_space(d);
  const int rank = H5Sget_simple_extent_ndims(space);
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  H5Sget_simple_extent_dims(space, dims.data(), nullptr);
  H5Sclose(space);
  dims[0] += extra;
  H5Dset_extent(d, dims.data());
  H5Dclose(d);
}

// File offset of the chunk that holds row `row` (the first index) of a chunked dataset, to
// flip a byte in its data.
inline haddr_t chunk_address(const std::filesystem::path& p, const char* path, hsize_t row = 0) {
  hid_t f = H5Fopen(p.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  hid_t d = H5Dopen2(f, path, H5P_DEFAULT);
  hid_t plist = H5Dget_create_plist(d);
  std::vector<hsize_t> chunk(8, 1), offset(8, 0);
  const int rank = H5Pget_chunk(plist, 8, chunk.data());
  H5Pclose(plist);
  offset[0] = row / chunk[0] * chunk[0];
  unsigned mask = 0;
  haddr_t addr = HADDR_UNDEF;
  hsize_t size = 0;
  if (rank > 0) H5Dget_chunk_info_by_coord(d, offset.data(), &mask, &addr, &size);
  H5Dclose(d);
  H5Fclose(f);
  return addr;
}

// File offset of a contiguous dataset's data (HADDR_UNDEF for a chunked or compact one).
inline haddr_t dataset_address(const std::filesystem::path& p, const char* path) {
  hid_t f = H5Fopen(p.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  hid_t d = H5Dopen2(f, path, H5P_DEFAULT);
  const haddr_t addr = H5Dget_offset(d);
  H5Dclose(d);
  H5Fclose(f);
  return addr;
}

inline void flip_byte(const std::filesystem::path& p, haddr_t at) {
  std::FILE* f = std::fopen(p.c_str(), "r+b");
  std::fseek(f, static_cast<long>(at), SEEK_SET);
  const int c = std::fgetc(f);
  std::fseek(f, static_cast<long>(at), SEEK_SET);
  std::fputc(c ^ 0x40, f);
  std::fclose(f);
}

}  // namespace grancyl::iotest
