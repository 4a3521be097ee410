// Binary PGM (P5) label images: 8-bit, one byte per pixel.
#pragma once

#include <cctype>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "sinew/core/error.hpp"
#include "sinew/io/file.hpp"

namespace sinew::io {

/// An 8-bit image, row by row from the top: pixel (x, y) at pixels[y * width + x].
struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> pixels;
  std::uint8_t at(int x, int y) const {
    return pixels[static_cast<std::size_t>(y) * std::size_t(width) + std::size_t(x)];
  }
};

/// The byte offset where an image's pixel data start, for error messages.
struct ImageFile {
  Image image;
  std::size_t data_offset = 0;
};

/// Parses the bytes `b` of a binary PGM (Netpbm P5, maxval 1..255); `name` names it in errors.
/// Throws InvalidInput naming the file and the byte offset for a bad header, a maxval above 255,
/// more pixels than `limits.max_voxels`, and pixel data that are truncated or followed by other
/// bytes (a second image). The pixels are the stored values, whatever the maxval.
/// Format: netpbm.sourceforge.net/doc/pgm.html.
inline ImageFile parse_pgm(const std::vector<std::uint8_t>& b, const std::string& name, const LoadLimits& limits = {}) {
  const std::string who = name + ": ";
  std::size_t at = 0;
  auto fail = [&](const std::string& what) -> void {
    throw InvalidInput(who + what + " at byte offset " + std::to_string(at));
  };
  if (b.size() < 2 || b[0] != 'P' || b[1] != '5') {
    at = 0;
    fail("not a binary PGM (it does not start with P5)");
  }
  at = 2;
  // whitespace and # comments between the header's fields
  auto skip = [&] {
    while (at < b.size()) {
      if (b[at] == '#') {
        while (at < b.size() && b[at] != '\n') ++at;
      } else if (std::isspace(b[at])) {
        ++at;
      } else {
        break;
      }
    }
  };
  auto field = [&](const char* what) {
    skip();
    if (at >= b.size()) fail(std::string("truncated header: no ") + what);
    if (!std::isdigit(b[at])) fail(std::string("corrupt header: ") + what + " is not a number");
    long v = 0;
    while (at < b.size() && std::isdigit(b[at])) {
      v = v * 10 + (b[at] - '0');
      if (v > 1000000) fail(std::string("corrupt header: ") + what + " is too large");
      ++at;
    }
    return v;
  };
  const long w = field("width"), h = field("height"), maxval = field("maxval");
  if (w <= 0 || h <= 0) fail("corrupt header: width and height must be positive");
  if (maxval < 1 || maxval > 255) fail("maxval " + std::to_string(maxval) + " is not 1..255 (only 8-bit images)");
  const std::size_t n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  if (n > limits.max_voxels)
    fail(std::to_string(w) + " x " + std::to_string(h) + " pixels are more than the " +
         std::to_string(limits.max_voxels) + " a stack may have here (LoadLimits::max_voxels)");
  if (at >= b.size() || !std::isspace(b[at])) fail("truncated header: no whitespace before the pixel data");
  ++at;  // exactly one whitespace byte
  const std::string size = std::to_string(w) + " x " + std::to_string(h) + " needs " + std::to_string(n) +
                           " bytes of pixel data from byte offset " + std::to_string(at);
  if (b.size() - at < n)
    throw InvalidInput(who + "truncated: " + size + ", the file has " + std::to_string(b.size() - at));
  if (b.size() - at > n)
    throw InvalidInput(who + size + ", the file has " + std::to_string(b.size() - at - n) +
                       " more (a second image, or a header that does not match the data)");
  ImageFile f;
  f.image.width = int(w), f.image.height = int(h);
  f.image.pixels.assign(b.begin() + std::ptrdiff_t(at), b.end());
  f.data_offset = at;
  return f;
}

/// Reads the binary PGM at `path` (parse_pgm); the file must be a regular file of at most
/// `limits.max_file_bytes`.
inline ImageFile read_pgm(const std::filesystem::path& path, const LoadLimits& limits = {}) {
  return parse_pgm(read_bytes(path, limits.max_file_bytes), detail::printable(path), limits);
}

/// Writes a binary PGM (maxval 255), by way of a temporary name.
inline void write_pgm(const std::filesystem::path& path, const Image& image) {
  const std::string header = "P5\n" + std::to_string(image.width) + " " + std::to_string(image.height) + "\n255\n";
  std::vector<std::uint8_t> bytes(header.begin(), header.end());
  bytes.insert(bytes.end(), image.pixels.begin(), image.pixels.end());
  write_bytes(path, bytes);
}

}  // namespace sinew::io
