// Canvas <-> PNG through libpng's simplified API (png_image_*).
#include "grancyl/plot/png_file.hpp"

#include <png.h>

#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

namespace grancyl::plot {

void write_png(const std::filesystem::path& path, const Canvas& canvas) {
  png_image image;
  std::memset(&image, 0, sizeof image);
  image.version = PNG_IMAGE_VERSION;
  image.width = static_cast<png_uint_32>(canvas.width());
  image.height = static_cast<png_uint_32>(canvas.height());
  image.format = PNG_FORMAT_RGB;
#ifdef PNG_IMAGE_FLAG_FAST
  image.flags |= PNG_IMAGE_FLAG_FAST;  // a few percent bigger, several times faster
#endif
  // Written beside the target and renamed, so that a reader (or a crash) never sees half a file.
  std::filesystem::path part = path;
  part += ".part";
  std::error_code ec;
  if (!png_image_write_to_file(&image, part.c_str(), 0, canvas.rgb().data(), 0, nullptr)) {
    const std::string message = image.message;
    png_image_free(&image);
    std::filesystem::remove(part, ec);
    throw std::runtime_error("cannot write " + path.string() + ": " + message);
  }
  std::filesystem::rename(part, path, ec);
  if (ec) {
    const std::string message = ec.message();
    std::filesystem::remove(part, ec);
    throw std::runtime_error("cannot write " + path.string() + ": " + message);
  }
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
