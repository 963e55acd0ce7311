#include "artifacts.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "errors.hpp"
#include "ids.hpp"

namespace grancyl::server {
namespace fs = std::filesystem;
namespace {

bool contains(std::string_view s, std::string_view part) {
  return s.find(part) != std::string_view::npos;
}

bool is_temporary(std::string_view name) {
  return name.ends_with(".tmp") || name.ends_with(".partial") || name.ends_with("~") ||
         contains(name, "/.") || name.starts_with(".");
}

std::int64_t mtime_ns_of(const struct stat& st) {
  return static_cast<std::int64_t>(st.st_mtim.tv_sec) * 1'000'000'000 + st.st_mtim.tv_nsec;
}

std::string etag_of(std::int64_t size, std::int64_t mtime_ns) {
  return std::to_string(size) + "-" + std::to_string(mtime_ns);
}

// lstat every component from run_dir down: each must exist and none may be a link.
struct stat lstat_inside(const fs::path& run_dir, std::string_view name) {
  if (auto why = check_artifact_name(name)) throw ServiceError(ErrorCode::kInvalidArgument, *why);
  fs::path p = run_dir;
  struct stat st {};
  const fs::path rel(std::string{name});
  for (const fs::path& part : rel) {
    p /= part;
    if (::lstat(p.c_str(), &st) != 0 || S_ISLNK(st.st_mode))
      throw ServiceError(ErrorCode::kNotFound, "no artifact '" + std::string(name) + "'");
  }
  if (!S_ISREG(st.st_mode))
    throw ServiceError(ErrorCode::kNotFound, "artifact '" + std::string(name) + "' is not a file");
  return st;
}

}  // namespace

ArtifactType classify_artifact(std::string_view name) {
  std::string lower(name);
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (lower == "scene.toml" || lower.ends_with(".toml")) return ArtifactType::kScene;
  if (contains(lower, "checkpoint") || contains(lower, "ckpt")) return ArtifactType::kCheckpoint;
  if (contains(lower, "snapshot") || contains(lower, "snap")) return ArtifactType::kSnapshot;
  if (contains(lower, "timeseries") || contains(lower, "time_series") || contains(lower, "series"))
    return ArtifactType::kTimeSeries;
  return ArtifactType::kOther;
}

std::vector<ArtifactInfo> list_artifacts(const fs::path& run_dir) {
  std::vector<ArtifactInfo> out;
  std::error_code ec;
  if (!fs::is_directory(run_dir, ec)) return out;
  fs::recursive_directory_iterator it(run_dir, fs::directory_options::none, ec), end;
  for (; !ec && it != end; it.increment(ec)) {
    const fs::directory_entry& e = *it;
    if (e.is_symlink(ec) || !e.is_regular_file(ec)) continue;
    const std::string name = fs::relative(e.path(), run_dir, ec).generic_string();
    if (ec || is_temporary(name) || check_artifact_name(name)) continue;
    struct stat st {};
    if (::lstat(e.path().c_str(), &st) != 0) continue;
    ArtifactInfo a;
    a.name = name;
    a.type = classify_artifact(name);
    a.size = st.st_size;
    a.mtime_ns = mtime_ns_of(st);
    a.etag = etag_of(a.size, a.mtime_ns);
    out.push_back(std::move(a));
  }
  std::sort(out.begin(), out.end(),
            [](const ArtifactInfo& a, const ArtifactInfo& b) { return a.name < b.name; });
  return out;
}

ArtifactInfo stat_artifact(const fs::path& run_dir, std::string_view name) {
  const struct stat st = lstat_inside(run_dir, name);
  ArtifactInfo a;
  a.name = std::string(name);
  a.type = classify_artifact(name);
  a.size = st.st_size;
  a.mtime_ns = mtime_ns_of(st);
  a.etag = etag_of(a.size, a.mtime_ns);
  return a;
}

std::string artifact_name_of(const fs::path& run_dir, const fs::path& p) {
  if (p.empty()) return {};
  const fs::path abs = p.is_absolute() ? p.lexically_normal() : (run_dir / p).lexically_normal();
  const fs::path rel = abs.lexically_relative(run_dir.lexically_normal());
  const std::string name = rel.generic_string();
  if (name.empty() || check_artifact_name(name)) return {};
  return name;
}

ArtifactReader::ArtifactReader(const fs::path& run_dir, std::string_view name) {
  lstat_inside(run_dir, name);
  const fs::path path = run_dir / fs::path(std::string{name});
  fd_ = ::open(path.c_str(), O_RDONLY | O_NOFOLLOW | O_CLOEXEC);
  struct stat st {};
  if (fd_ < 0 || ::fstat(fd_, &st) != 0 || !S_ISREG(st.st_mode)) {
    if (fd_ >= 0) ::close(fd_);
    throw ServiceError(ErrorCode::kNotFound, "cannot open artifact '" + std::string(name) + "'");
  }
  info_.name = std::string(name);
  info_.type = classify_artifact(name);
  info_.size = st.st_size;
  info_.mtime_ns = mtime_ns_of(st);
  info_.etag = etag_of(info_.size, info_.mtime_ns);
}

ArtifactReader::~ArtifactReader() {
  if (fd_ >= 0) ::close(fd_);
}

std::string ArtifactReader::read(std::int64_t offset, std::int64_t length) const {
  if (offset < 0 || length < 0)
    throw ServiceError(ErrorCode::kInvalidArgument, "offset and length must not be negative");
  std::string buf(static_cast<std::size_t>(length), '\0');
  std::size_t got = 0;
  while (got < buf.size()) {
    const ssize_t n = ::pread(fd_, buf.data() + got, buf.size() - got,
                              static_cast<off_t>(offset + static_cast<std::int64_t>(got)));
    if (n < 0 && errno == EINTR) continue;
    if (n < 0)
      throw ServiceError(ErrorCode::kInternal,
                         "reading artifact '" + info_.name + "': " + std::strerror(errno));
    if (n == 0) break;  // end of file
    got += static_cast<std::size_t>(n);
  }
  buf.resize(got);
  return buf;
}

std::string ArtifactReader::current_etag() const {
  struct stat st {};
  if (::fstat(fd_, &st) != 0) return {};
  return etag_of(st.st_size, mtime_ns_of(st));
}

}  // namespace grancyl::server
