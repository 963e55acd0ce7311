#include "durable_write.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>
#include <system_error>

#include "grancyl/io/errors.hpp"

namespace grancyl::io::detail {

void sync_path(const std::filesystem::path& p, bool directory) {
  const int fd = ::open(p.c_str(), O_RDONLY | (directory ? O_DIRECTORY : 0));
  if (fd < 0) throw WriteError(p, std::string("cannot open for fsync: ") + std::strerror(errno));
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  if (rc != 0) throw WriteError(p, std::string("fsync failed: ") + std::strerror(err));
}

void require_free_space(const std::filesystem::path& file, std::uintmax_t bytes) {
  constexpr std::uintmax_t kMargin = 64u << 10;  // HDF5 metadata that grows with the data
  std::error_code ec;
  const auto dir = file.has_parent_path() ? file.parent_path() : std::filesystem::path(".");
  const auto space = std::filesystem::space(dir, ec);
  if (!ec && space.available < bytes + kMargin) {
    throw WriteError(file, "disk full: " + std::to_string(space.available) +
                               " bytes free, this write needs about " +
                               std::to_string(bytes + kMargin));
  }
}

void write_bytes(const std::filesystem::path& file, const std::vector<char>& bytes) {
  const int fd = ::open(file.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw WriteError(file, std::string("cannot create: ") + std::strerror(errno));
  std::size_t done = 0;
  int err = 0;
  while (done < bytes.size()) {
    const ssize_t w = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) {
      err = w < 0 ? errno : EIO;
      break;
    }
    done += static_cast<std::size_t>(w);
  }
  if (!err && ::fsync(fd) != 0) err = errno;
  if (::close(fd) != 0 && !err) err = errno;
  if (err) {
    ::unlink(file.c_str());
    throw WriteError(file, std::string("write failed: ") + std::strerror(err));
  }
}

void durable_rename(const std::filesystem::path& tmp, const std::filesystem::path& target) {
  sync_path(tmp, false);
  std::error_code ec;
  std::filesystem::rename(tmp, target, ec);
  if (ec) throw WriteError(target, "cannot rename " + tmp.string() + ": " + ec.message());
  const auto dir = target.has_parent_path() ? target.parent_path() : std::filesystem::path(".");
  sync_path(dir, true);
}

}  // namespace grancyl::io::detail
