// Files of a run directory offered for download. Names are checked with check_artifact_name
// and resolved without following symbolic links, so nothing outside the run directory is read.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace grancyl::server {

enum class ArtifactType : int {  // values equal grancyl.v1.ArtifactKind
  kCheckpoint = 1,
  kSnapshot = 2,
  kTimeSeries = 3,
  kScene = 4,
  kOther = 5,
};

struct ArtifactInfo {
  std::string name;  // relative to the run directory, '/' separated
  ArtifactType type = ArtifactType::kOther;
  std::int64_t size = 0;      // bytes
  std::int64_t mtime_ns = 0;  // modification time, nanoseconds since the epoch
  std::string etag;           // size and mtime: changes whenever the file does
};

// Classifies by name (checkpoint / snapshot / time series / scene.toml).
ArtifactType classify_artifact(std::string_view name);

// Regular files under run_dir (recursively; links and temporary files skipped), sorted by name.
std::vector<ArtifactInfo> list_artifacts(const std::filesystem::path& run_dir);

// Stats one artifact. Throws ServiceError: kInvalidArgument for a bad name, kNotFound if it is
// not a regular file inside run_dir (links anywhere on the path are refused).
ArtifactInfo stat_artifact(const std::filesystem::path& run_dir, std::string_view name);

// The artifact name of a path the engine reported (absolute or relative to run_dir); empty if
// the path is not inside run_dir.
std::string artifact_name_of(const std::filesystem::path& run_dir, const std::filesystem::path& p);

// One artifact opened for a download. Every chunk comes from the same open file, so a file
// replaced by rename mid-download (snapshots.h5.xmf) is still sent as one version; a change
// in place (the open file's size or mtime) shows as a new etag in current_etag().
class ArtifactReader {
 public:
  // Checks the name as stat_artifact does (same errors), then opens without following links.
  ArtifactReader(const std::filesystem::path& run_dir, std::string_view name);
  ~ArtifactReader();
  ArtifactReader(const ArtifactReader&) = delete;
  ArtifactReader& operator=(const ArtifactReader&) = delete;

  const ArtifactInfo& info() const { return info_; }  // as opened
  // Up to `length` bytes at `offset` (fewer at the end of the file).
  std::string read(std::int64_t offset, std::int64_t length) const;
  std::string current_etag() const;  // of the open file now

 private:
  ArtifactInfo info_;
  int fd_ = -1;
};

}  // namespace grancyl::server
