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

std::filesystem::path salvage_name(const std::filesystem::path& file) {
  std::filesystem::path tmp = file;
  tmp += ".salvage.tmp";
  return tmp;
}

std::filesystem::path set_damaged_aside(const std::filesystem::path& file,
                                        const std::filesystem::path* replacement) {
  const auto dir = file.has_parent_path() ? file.parent_path() : std::filesystem::path(".");
  std::error_code ec;
  if (!replacement) {
    const std::filesystem::path aside = damaged_name(file);
    std::filesystem::rename(file, aside, ec);
    if (ec) throw WriteError(file, "cannot move it to " + aside.string() + ": " + ec.message());
    sync_path(dir, true);
    return aside;
  }
  // A crash between the link and the rename below left the damaged file under both names:
  // that name is kept, not a second one made.
  std::filesystem::path aside = file;
  aside += ".damaged";
  for (int k = 2; std::filesystem::exists(std::filesystem::symlink_status(aside, ec)); ++k) {
    if (std::filesystem::equivalent(file, aside, ec)) {
      durable_rename(*replacement, file);
      return aside;
    }
    aside = file;
    aside += ".damaged." + std::to_string(k);
  }
  std::filesystem::create_hard_link(file, aside, ec);
  if (ec == std::errc::file_exists) throw WriteError(file, aside.string() + " appeared meanwhile");
  if (ec) {
    // A file system without hard links: a copy, on disk before the original is replaced.
    std::error_code copy_ec;
    std::filesystem::copy_file(file, aside, copy_ec);
    try {
      if (copy_ec)
        throw WriteError(file, "cannot keep it as " + aside.string() + ": " + ec.message());
      sync_path(aside, false);
    } catch (...) {
      if (!copy_ec) std::filesystem::remove(aside, copy_ec);  // only the copy made here
      throw;
    }
  }
  try {
    durable_rename(*replacement, file);
  } catch (...) {
    std::filesystem::remove(aside, ec);  // made above: `file` is still the damaged file
    throw;
  }
  return aside;
}

}  // namespace grancyl::io::detail
