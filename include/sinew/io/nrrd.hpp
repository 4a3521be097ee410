// NRRD label volumes as 3D Slicer writes them: an attached header, 8-bit unsigned samples, raw
// or gzip encoding (gzip where sinew is built with zlib).
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#if defined(SINEW_WITH_ZLIB)
#include <zlib.h>
#endif

#include "sinew/core/error.hpp"
#include "sinew/io/file.hpp"

namespace sinew::io {

/// An 8-bit volume: voxel (x, y, z) at data[(z * ny + y) * nx + x]; z is the slice index.
struct Volume {
  std::array<int, 3> size{0, 0, 0};
  std::vector<std::uint8_t> data;
  std::size_t data_offset = 0;  ///< where the samples start in the file (raw encoding)
};

namespace detail {

inline std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t\r"), b = s.find_last_not_of(" \t\r");
  return a == std::string::npos ? std::string() : s.substr(a, b - a + 1);
}

#if defined(SINEW_WITH_ZLIB)
/// Inflates gzip data; throws InvalidInput naming `who` if it is corrupt or short.
inline std::vector<std::uint8_t> gunzip(const std::string& who, const std::uint8_t* in, std::size_t n,
                                        std::size_t expected) {
  std::vector<std::uint8_t> out(expected);
  z_stream z{};
  if (inflateInit2(&z, 16 + MAX_WBITS) != Z_OK) throw InvalidInput(who + "zlib: cannot start inflating");
  z.next_in = const_cast<Bytef*>(in);
  z.avail_in = static_cast<uInt>(n);
  z.next_out = out.data();
  z.avail_out = static_cast<uInt>(expected);
  const int rc = inflate(&z, Z_FINISH);
  const std::size_t got = expected - z.avail_out;
  inflateEnd(&z);
  if (rc != Z_STREAM_END || got != expected)
    throw InvalidInput(who + "corrupt or truncated gzip data: " + std::to_string(got) + " of " +
                       std::to_string(expected) + " bytes inflated" + (z.msg ? std::string(" (") + z.msg + ")" : ""));
  return out;
}
#endif

}  // namespace detail

/// Reads a 3D NRRD volume of unsigned 8-bit samples (type uchar / unsigned char / uint8 /
/// uint8_t), raw or gzip encoded, with an attached header ("NRRD000x", "key: value" lines,
/// then a blank line). Throws InvalidInput naming the file and the line or byte offset for a
/// bad magic, a missing or unsupported field, a detached data file, and truncated or corrupt
/// data. Format: teem.sourceforge.net/nrrd/format.html. The voxel spacing comes from the
/// manifest, not from the NRRD's space directions (in Slicer's files they are in mm).
inline Volume read_nrrd(const std::filesystem::path& path) {
  const std::vector<std::uint8_t> b = read_bytes(path);
  const std::string who = path.string() + ": ";
  std::size_t at = 0, line_no = 0;
  auto next_line = [&](std::string& line) {
    if (at >= b.size()) return false;
    const auto end = std::find(b.begin() + std::ptrdiff_t(at), b.end(), std::uint8_t('\n'));
    line.assign(b.begin() + std::ptrdiff_t(at), end);
    at = end == b.end() ? b.size() : std::size_t(end - b.begin()) + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    return true;
  };
  std::string line;
  if (!next_line(line) || line.rfind("NRRD000", 0) != 0)
    throw InvalidInput(who + "line 1: not a NRRD file (it does not start with NRRD000x)");
  std::string type, encoding;
  int dimension = 0;
  std::array<long, 3> sizes{0, 0, 0};
  std::size_t sizes_line = 0;
  bool blank = false;
  while (next_line(line)) {
    if (line.empty()) {
      blank = true;
      break;
    }
    if (line[0] == '#') continue;
    const auto colon = line.find(':');
    if (colon == std::string::npos || line.compare(colon, 3, ":= ") == 0) continue;  // key:=value pairs
    const std::string key = detail::trim(line.substr(0, colon)), value = detail::trim(line.substr(colon + 1));
    const std::string where = who + "line " + std::to_string(line_no) + ": ";
    if (key == "type") {
      type = value;
    } else if (key == "dimension") {
      dimension = std::atoi(value.c_str());
    } else if (key == "sizes") {
      std::istringstream s(value);
      std::vector<long> v;
      long x;
      while (s >> x) v.push_back(x);
      if (v.size() != 3 || v[0] <= 0 || v[1] <= 0 || v[2] <= 0)
        throw InvalidInput(where + "sizes must be three positive numbers, not '" + value + "'");
      sizes = {v[0], v[1], v[2]};
      sizes_line = line_no;
    } else if (key == "encoding") {
      encoding = value;
    } else if (key == "data file" || key == "datafile") {
      throw InvalidInput(where + "detached data files are not read; save the volume with its data attached (.nrrd)");
    }
  }
  if (!blank) throw InvalidInput(who + "truncated header: no blank line before the data");
  if (type != "uchar" && type != "unsigned char" && type != "uint8" && type != "uint8_t")
    throw InvalidInput(who + "type '" + type + "' is not an 8-bit unsigned label type (uchar)");
  if (dimension != 3) throw InvalidInput(who + "dimension " + std::to_string(dimension) + " is not 3");
  if (sizes_line == 0) throw InvalidInput(who + "no sizes field");
  const std::size_t n = std::size_t(sizes[0]) * std::size_t(sizes[1]) * std::size_t(sizes[2]);
  Volume vol;
  vol.size = {int(sizes[0]), int(sizes[1]), int(sizes[2])};
  vol.data_offset = at;
  if (encoding == "raw") {
    if (b.size() - at < n)
      throw InvalidInput(who + "truncated: " + std::to_string(sizes[0]) + " x " + std::to_string(sizes[1]) + " x " +
                         std::to_string(sizes[2]) + " needs " + std::to_string(n) + " bytes from byte offset " +
                         std::to_string(at) + ", the file has " + std::to_string(b.size() - at));
    vol.data.assign(b.begin() + std::ptrdiff_t(at), b.begin() + std::ptrdiff_t(at + n));
  } else if (encoding == "gzip" || encoding == "gz") {
#if defined(SINEW_WITH_ZLIB)
    vol.data = detail::gunzip(who + "byte offset " + std::to_string(at) + ": ", b.data() + at, b.size() - at, n);
#else
    throw InvalidInput(who + "gzip encoding needs sinew built with zlib (SINEW_WITH_ZLIB); or save it raw");
#endif
  } else {
    throw InvalidInput(who + "encoding '" + encoding + "' is not read (raw or gzip)");
  }
  return vol;
}

/// Writes a raw-encoded 3D uchar NRRD with spacings `spacing` [m], by way of a temporary name.
inline void write_nrrd(const std::filesystem::path& path, const Volume& vol, const std::array<double, 3>& spacing) {
  std::ostringstream h;
  h << "NRRD0004\n# written by sinew\ntype: uchar\ndimension: 3\nsizes: " << vol.size[0] << ' ' << vol.size[1] << ' '
    << vol.size[2] << "\nspacings: " << spacing[0] << ' ' << spacing[1] << ' ' << spacing[2] << "\nencoding: raw\n\n";
  const std::string header = h.str();
  std::vector<std::uint8_t> bytes(header.begin(), header.end());
  bytes.insert(bytes.end(), vol.data.begin(), vol.data.end());
  write_bytes(path, bytes);
}

}  // namespace sinew::io
