// 8-bit grayscale PNG label images, read through libpng's row API with no transform (where sinew
// is built with libpng: SINEW_WITH_PNG).
#pragma once

#include <csetjmp>
#include <cstdint>
#include <cstdio>
#include <cstring>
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

#if defined(SINEW_WITH_PNG)
namespace detail {

/// The bytes being decoded and libpng's last error message.
struct PngSource {
  const std::uint8_t* data;
  std::size_t size, at;
  char message[256];
};

inline void png_fail(png_structp png, png_const_charp message) {
  auto* src = static_cast<PngSource*>(png_get_error_ptr(png));
  std::snprintf(src->message, sizeof src->message, "%s", message ? message : "libpng error");
  png_longjmp(png, 1);
}
inline void png_warn(png_structp, png_const_charp) {}
inline void png_take(png_structp png, png_bytep out, png_size_t n) {
  auto* src = static_cast<PngSource*>(png_get_io_ptr(png));
  if (src->size - src->at < n) png_error(png, "the file ends inside a chunk");
  std::memcpy(out, src->data + src->at, n);
  src->at += n;
}

// The two halves of a decode, each with its own setjmp for libpng's errors and nothing but plain
// values in its frame (a longjmp skips destructors). False on an error, with the message in src.
inline bool png_read_header(png_structp png, png_infop info, png_uint_32& w, png_uint_32& h, int& depth, int& colour,
                            int& interlace) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_read_info(png, info);
  png_get_IHDR(png, info, &w, &h, &depth, &colour, &interlace, nullptr, nullptr);
  return true;
}
inline bool png_read_rows(png_structp png, png_infop info, png_bytepp rows, int interlace, png_size_t& row_bytes) {
  if (setjmp(png_jmpbuf(png))) return false;
  if (interlace != PNG_INTERLACE_NONE) png_set_interlace_handling(png);
  png_read_update_info(png, info);
  row_bytes = png_get_rowbytes(png, info);
  png_read_image(png, rows);
  png_read_end(png, nullptr);
  return true;
}

}  // namespace detail
#endif

/// Parses the bytes `b` of an 8-bit grayscale PNG with no alpha (a label image: its values are
/// labels, so a colour, palette, alpha, 16-bit or 1-, 2- or 4-bit file is refused rather than
/// converted); `name` names it in errors. The rows are read as stored, with no transform: a gAMA,
/// sRGB or iCCP chunk changes no label. Throws InvalidInput naming the file, with libpng's message
/// for a truncated or corrupt one, and for more pixels than `limits.max_voxels` or than the file's
/// compressed data can inflate to (checked before the pixels are allocated). The byte offset of
/// the pixel data is not defined for PNG (compressed); ImageFile::data_offset is 0.
inline ImageFile parse_png(const std::vector<std::uint8_t>& b, const std::string& name, const LoadLimits& limits = {}) {
#if defined(SINEW_WITH_PNG)
  const std::string who = name + ": ";
  detail::PngSource src{b.data(), b.size(), 0, {0}};
  if (b.size() < 8 || png_sig_cmp(b.data(), 0, 8) != 0)
    throw InvalidInput(who + "not a PNG (no PNG signature at byte offset 0)");
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &src, detail::png_fail, detail::png_warn);
  if (!png) throw InvalidInput(who + "libpng: cannot start reading");
  png_infop info = png_create_info_struct(png);
  struct Destroy {
    png_structp* png;
    png_infop* info;
    ~Destroy() { png_destroy_read_struct(png, info, nullptr); }
  } destroy_at_exit{&png, &info};
  if (!info) throw InvalidInput(who + "libpng: cannot start reading");
  png_set_read_fn(png, &src, detail::png_take);
  png_uint_32 w = 0, h = 0;
  int depth = 0, colour = 0, interlace = 0;
  if (!detail::png_read_header(png, info, w, h, depth, colour, interlace))
    throw InvalidInput(who + "not a readable PNG (" + src.message + ")");
  if (colour != PNG_COLOR_TYPE_GRAY)
    throw InvalidInput(who +
                       "not an 8-bit grayscale PNG without alpha (a label image must hold its labels "
                       "as gray values, not colours or a palette)");
  if (depth != 8)
    throw InvalidInput(who + "a " + std::to_string(depth) +
                       "-bit grayscale PNG; labels are read from 8-bit images only (a reader would rescale these)");
  const std::uint64_t n = std::uint64_t(w) * std::uint64_t(h);
  if (n > limits.max_voxels)
    throw InvalidInput(who + std::to_string(w) + " x " + std::to_string(h) + " pixels are more than the " +
                       std::to_string(limits.max_voxels) + " a stack may have here (LoadLimits::max_voxels)");
  // each row inflates to a filter byte and its pixels
  if ((std::uint64_t(w) + 1) * std::uint64_t(h) > detail::max_inflated(b.size()))
    throw InvalidInput(who + std::to_string(w) + " x " + std::to_string(h) + " pixels, more than the " +
                       std::to_string(b.size()) + " bytes of the file can inflate to");
  ImageFile f;
  f.image.width = int(w), f.image.height = int(h);
  f.image.pixels.resize(std::size_t(n));
  std::vector<png_bytep> rows(h);
  for (png_uint_32 y = 0; y < h; ++y) rows[y] = f.image.pixels.data() + std::size_t(y) * w;
  png_size_t row_bytes = 0;
  if (!detail::png_read_rows(png, info, rows.data(), interlace, row_bytes))
    throw InvalidInput(who + "truncated or corrupt PNG data (" + src.message + ")");
  if (row_bytes != w)
    throw InvalidInput(who + "libpng gives rows of " + std::to_string(row_bytes) + " bytes, not " + std::to_string(w));
  return f;
#else
  (void)b, (void)limits;
  throw InvalidInput(name + ": PNG slices need sinew built with libpng (SINEW_WITH_PNG); or use PGM");
#endif
}

/// Reads the PNG at `path` (parse_png); the file must be a regular file of at most
/// `limits.max_file_bytes`.
inline ImageFile read_png(const std::filesystem::path& path, const LoadLimits& limits = {}) {
#if defined(SINEW_WITH_PNG)
  return parse_png(read_bytes(path, limits.max_file_bytes), detail::printable(path), limits);
#else
  (void)limits;
  throw InvalidInput(detail::printable(path) +
                     ": PNG slices need sinew built with libpng (SINEW_WITH_PNG); or use PGM");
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
