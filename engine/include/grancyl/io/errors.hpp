// Exceptions of the HDF5 output layer. Every failure reading or writing a grancyl file ends in
// one of these (never a crash, never HDF5's own error printout), and each names the file and,
// where one is to blame, the object inside it.
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>

namespace grancyl::io {

// A file that is not what it claims to be: not HDF5, truncated, a missing group, a dataset of
// the wrong shape or type, values out of range.
class FileFormatError : public std::runtime_error {
 public:
  FileFormatError(const std::filesystem::path& file, const std::string& object,
                  const std::string& problem);
  const std::filesystem::path& file() const { return file_; }
  const std::string& object() const { return object_; }  // HDF5 path; empty: the file itself

 private:
  std::filesystem::path file_;
  std::string object_;
};

// A file that cannot be opened now for a reason outside it: another process holds it open
// (HDF5's file lock: a reader or a writer elsewhere), or its permissions. The file itself is
// fine, so it must not be set aside as damaged; a FileFormatError still, for the callers that
// only need to know the file cannot be opened now.
class FileUnavailable : public FileFormatError {
 public:
  using FileFormatError::FileFormatError;
};

// Writing failed (disk full, permissions, I/O error). Whatever the file replaced is untouched.
class WriteError : public std::runtime_error {
 public:
  WriteError(const std::filesystem::path& file, const std::string& problem);
  const std::filesystem::path& file() const { return file_; }

 private:
  std::filesystem::path file_;
};

// A readable checkpoint that must not be used for this run: another format version, or a
// physics setting that differs from the scene being resumed.
class CheckpointMismatch : public std::runtime_error {
 public:
  CheckpointMismatch(const std::filesystem::path& file, const std::string& key,
                     const std::string& stored, const std::string& expected);
  const std::filesystem::path& file() const { return file_; }
  const std::string& key() const { return key_; }            // e.g. "force.k_n"
  const std::string& stored() const { return stored_; }      // value in the checkpoint
  const std::string& expected() const { return expected_; }  // value in the scene

 private:
  std::filesystem::path file_;
  std::string key_, stored_, expected_;
};

// A run's output that a resume cannot append to without changing what its columns mean: the
// scene's profile geometry (output.axial_bin, output.radial_bin) is not the file's. Appending
// would put rows of two geometries in one dataset with nothing to tell them apart.
class OutputMismatch : public std::runtime_error {
 public:
  OutputMismatch(const std::filesystem::path& file, const std::string& key,
                 const std::string& stored, const std::string& expected);
  const std::filesystem::path& file() const { return file_; }
  const std::string& key() const { return key_; }  // the scene key, e.g. "output.axial_bin"

 private:
  std::filesystem::path file_;
  std::string key_;
};

// Checkpoint files are present but none can be read (damaged, or unreadable for now:
// permissions, a lock). Starting afresh would cut the run's time series and snapshots, so a
// run refuses to; restoring a checkpoint (or its permissions) lets it resume.
class NoReadableCheckpoint : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Whether a write error's message is the environment's (no space, permissions, a read-only
// file system, a quota, the device) rather than damage in the file written.
bool environment_error(const std::string& message);

// Where a damaged file is moved to keep what it holds: "<file>.damaged", or "<file>.damaged.2",
// ".3", ... the first name not taken, so that a second damaged copy never replaces the first.
std::filesystem::path damaged_name(const std::filesystem::path& file);

}  // namespace grancyl::io
