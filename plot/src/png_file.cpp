// Canvas <-> PNG through libpng's simplified API (png_image_*).
#include "grancyl/plot/png_file.hpp"

#include <png.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

namespace grancyl::plot {
namespace {

// The mode a new file gets here (0666 less the umask), or the old file's when replacing one.
mode_t mode_for(const std::filesystem::path& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode)) return st.st_mode & 07777;
  const mode_t mask = ::umask(0);
  ::umask(mask);
  return 0666 & ~mask;
}

}  // namespace

void write_png(const std::filesystem::path& path, const Canvas& canvas) {
  // Written to a file of its own beside the target and renamed over it, so that a reader (or
  // a crash, or a second writer of the same picture) never sees half a file.
  std::string part = path.string() + ".part.XXXXXX";
  const int fd = ::mkstemp(part.data());
  if (fd < 0)
    throw std::runtime_error("cannot write " + path.string() + ": " + std::strerror(errno));
  std::error_code ec;
  auto fail = [&](const std::string& why) {
    std::filesystem::remove(part, ec);
    throw std::runtime_error("cannot write " + path.string() + ": " + why);
  };
  ::fchmod(fd, mode_for(path));
  std::FILE* out = ::fdopen(fd, "wb");
  if (!out) {
    ::close(fd);
    fail(std::strerror(errno));
  }
  png_image image;
  std::memset(&image, 0, sizeof image);
  image.version = PNG_IMAGE_VERSION;
  image.width = static_cast<png_uint_32>(canvas.width());
  image.height = static_cast<png_uint_32>(canvas.height());
  image.format = PNG_FORMAT_RGB;
#ifdef PNG_IMAGE_FLAG_FAST
  image.flags |= PNG_IMAGE_FLAG_FAST;  // a few percent bigger, several times faster
#endif
  const bool written = png_image_write_to_stdio(&image, out, 0, canvas.rgb().data(), 0, nullptr);
  const std::string message = written ? "" : image.message;
  png_image_free(&image);
  const bool closed = std::fclose(out) == 0;
  if (!written) fail(message);
  if (!closed) fail(std::strerror(errno));
  std::filesystem::rename(part, path, ec);
  if (ec) fail(ec.message());
}

Canvas read_png(const std::filesystem::path& path) {
  png_image image;
  std::memset(&image, 0, sizeof image);
  image.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&image, path.c_str()))
    throw std::runtime_error("cannot read " + path.string() + ": " + image.message);
  image.format = PNG_FORMAT_RGB;
  std::vector<std::uint8_t> buffer(PNG_IMAGE_SIZE(image));
  if (!png_image_finish_read(&image, nullptr, buffer.data(), 0, nullptr)) {
    const std::string message = image.message;
    png_image_free(&image);
    throw std::runtime_error("cannot decode " + path.string() + ": " + message);
  }
  Canvas canvas(static_cast<int>(image.width), static_cast<int>(image.height));
  std::copy(buffer.begin(), buffer.end(), canvas.pixel_data());
  return canvas;
}

}  // namespace grancyl::plot
