// 8-bit grayscale PNG label images, through libpng's simplified API (where sinew is built with
// libpng: SINEW_WITH_PNG).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "sinew/core/error.hpp"
#include "sinew/io/file.hpp"
#include "sinew/io/pgm.hpp"

#if defined(SINEW_WITH_PNG)
#include <png.h>
#endif

namespace sinew::io {

/// Whether this build reads PNG slices.
inline constexpr bool png_supported =
#if defined(SINEW_WITH_PNG)
    true;
#else
    false;
#endif

/// Reads an 8-bit grayscale PNG with no alpha (a label image: its values are labels, so a colour,
/// palette, alpha or 16-bit file is refused rather than converted). Throws InvalidInput naming
/// the file, with libpng's message for a truncated or corrupt one. The byte offset of the pixel
/// data is not defined for PNG (compressed); ImageFile::data_offset is 0.
inline ImageFile read_png(const std::filesystem::path& path) {
#if defined(SINEW_WITH_PNG)
  png_image im{};
  im.version = PNG_IMAGE_VERSION;
  const std::string who = path.string() + ": ";
  if (!png_image_begin_read_from_file(&im, path.string().c_str()))
    throw InvalidInput(who + "not a readable PNG (" + im.message + ")");
  if (im.format != PNG_FORMAT_GRAY) {
    png_image_free(&im);
    throw InvalidInput(who +
                       "not an 8-bit grayscale PNG without alpha (a label image must hold its labels "
                       "as gray values, not colours or a palette)");
  }
  ImageFile f;
  f.image.width = int(im.width), f.image.height = int(im.height);
  f.image.pixels.resize(PNG_IMAGE_SIZE(im));
  if (!png_image_finish_read(&im, nullptr, f.image.pixels.data(), 0, nullptr)) {
    const std::string msg = im.message;
    png_image_free(&im);
    throw InvalidInput(who + "truncated or corrupt PNG data (" + msg + ")");
  }
  return f;
#else
  throw InvalidInput(path.string() + ": PNG slices need sinew built with libpng (SINEW_WITH_PNG); or use PGM");
#endif
}

/// Writes an 8-bit grayscale PNG, by way of a temporary name (write_bytes).
inline void write_png(const std::filesystem::path& path, const Image& image) {
#if defined(SINEW_WITH_PNG)
  png_image im{};
  im.version = PNG_IMAGE_VERSION;
  im.width = png_uint_32(image.width), im.height = png_uint_32(image.height);
  im.format = PNG_FORMAT_GRAY;
  // compressed in memory: the size first, then the data
  png_alloc_size_t size = 0;
  if (!png_image_write_get_memory_size(im, size, 0, image.pixels.data(), 0, nullptr))
    throw InvalidInput(path.string() + ": cannot encode PNG (" + im.message + ")");
  std::vector<std::uint8_t> bytes(size);
  if (!png_image_write_to_memory(&im, bytes.data(), &size, 0, image.pixels.data(), 0, nullptr))
    throw InvalidInput(path.string() + ": cannot encode PNG (" + im.message + ")");
  bytes.resize(size);
  write_bytes(path, bytes);
#else
  (void)image;
  throw InvalidInput(path.string() + ": writing PNG needs sinew built with libpng (SINEW_WITH_PNG)");
#endif
}

}  // namespace sinew::io
