#include "fuzz_util.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cstdlib>
#include <stdexcept>
#include <string>

namespace grancyl::fuzz {

const std::filesystem::path& input_file(const std::uint8_t* data, std::size_t size,
                                        const char* suffix) {
  static const std::filesystem::path path = [&] {
    std::filesystem::path dir = "/tmp";
    if (const char* t = std::getenv("TMPDIR"); t && *t)
      dir = t;
    else if (std::filesystem::is_directory("/dev/shm"))
      dir = "/dev/shm";
    auto p = dir / ("grancyl-fuzz-" + std::to_string(::getpid()) + suffix);
    static std::string to_remove;
    to_remove = p.string();
    std::atexit([] { ::unlink(to_remove.c_str()); });
    return p;
  }();
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
  if (fd < 0) std::abort();
  std::size_t done = 0;
  while (done < size) {
    const ssize_t w = ::write(fd, data + done, size - done);
    if (w <= 0) std::abort();
    done += static_cast<std::size_t>(w);
  }
  ::close(fd);
  return path;
}

}  // namespace grancyl::fuzz
