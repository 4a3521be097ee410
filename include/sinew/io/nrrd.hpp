// NRRD label volumes as 3D Slicer writes them: an attached header, 8-bit unsigned samples, raw
// or gzip encoding (gzip where sinew is built with zlib).
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <map>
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
  /// The voxel size the file's header gives [m] (a NIfTI's pixdim in its xyzt_units), or zeros
  /// where it gives none (a NRRD's spacings are not read).
  std::array<double, 3> spacing{0, 0, 0};
};

namespace detail {

inline std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t\r"), b = s.find_last_not_of(" \t\r");
  return a == std::string::npos ? std::string() : s.substr(a, b - a + 1);
}

/// The words of `s`, split at spaces and tabs.
inline std::vector<std::string> words(const std::string& s) {
  std::vector<std::string> w;
  std::size_t at = 0;
  while (true) {
    at = s.find_first_not_of(" \t\r", at);
    if (at == std::string::npos) return w;
    const std::size_t end = std::min(s.find_first_of(" \t\r", at), s.size());
    w.push_back(s.substr(at, end - at));
    at = end;
  }
}

/// `word` as a whole number of at most `max`: digits only, no sign, checked for overflow before
/// each multiplication. False for anything else.
inline bool parse_count(const std::string& word, std::uint64_t max, std::uint64_t& out) {
  if (word.empty() || word.size() > 20) return false;
  std::uint64_t v = 0;
  for (const char c : word) {
    if (c < '0' || c > '9') return false;
    const auto d = std::uint64_t(c - '0');
    if (v > (max - d) / 10) return false;
    v = v * 10 + d;
  }
  out = v;
  return true;
}

#if defined(SINEW_WITH_ZLIB)
/// Inflates one gzip stream to exactly `expected` bytes, in chunks: the output grows as data
/// arrive (never past `expected`), so a short stream that declares a large size allocates only
/// what it inflates to. Throws InvalidInput naming `who` if it is corrupt, short, longer than
/// `expected`, or followed by other bytes.
inline std::vector<std::uint8_t> gunzip(const std::string& who, const std::uint8_t* in, std::size_t n,
                                        std::size_t expected) {
  std::vector<std::uint8_t> out;
  z_stream z{};
  if (inflateInit2(&z, 16 + MAX_WBITS) != Z_OK) throw InvalidInput(who + "zlib: cannot start inflating");
  struct End {
    z_stream* z;
    ~End() { inflateEnd(z); }
  } end_at_exit{&z};
  constexpr std::size_t chunk_in = std::size_t(1) << 30, first_out = std::size_t(1) << 20;
  std::size_t fed = 0, got = 0;
  int rc = Z_OK;
  while (rc != Z_STREAM_END) {
    if (z.avail_in == 0 && fed < n) {
      const std::size_t take = std::min(chunk_in, n - fed);
      z.next_in = const_cast<Bytef*>(in + fed);
      z.avail_in = static_cast<uInt>(take);
      fed += take;
    }
    if (got == out.size()) {
      if (out.size() == expected) {
        // every declared byte is there: the stream must end here, with no more output
        std::uint8_t probe = 0;
        z.next_out = &probe;
        z.avail_out = 1;
        rc = inflate(&z, Z_NO_FLUSH);
        if (z.avail_out == 0)
          throw InvalidInput(who + "the gzip data inflate to more than the " + std::to_string(expected) +
                             " bytes the sizes declare");
        if (rc == Z_OK && z.avail_in == 0 && fed < n) continue;  // more input to read before the end
        break;  // the end (Z_STREAM_END), or data that stop or break before it
      }
      out.resize(std::min(expected, std::max(first_out, 2 * out.size())));
    }
    z.next_out = out.data() + got;
    z.avail_out = static_cast<uInt>(std::min<std::size_t>(out.size() - got, chunk_in));
    const uInt before = z.avail_out;
    rc = inflate(&z, Z_NO_FLUSH);
    got += before - z.avail_out;
    if (rc == Z_BUF_ERROR && z.avail_in == 0 && fed == n) break;  // the input ended early
    if (rc != Z_OK && rc != Z_STREAM_END && rc != Z_BUF_ERROR) break;
  }
  if (rc != Z_STREAM_END || got != expected)
    throw InvalidInput(who + "corrupt or truncated gzip data: " + std::to_string(got) + " of " +
                       std::to_string(expected) + " bytes inflated" + (z.msg ? std::string(" (") + z.msg + ")" : ""));
  const std::size_t rest = std::size_t(z.avail_in) + (n - fed);
  if (rest > 0) throw InvalidInput(who + std::to_string(rest) + " bytes follow the gzip stream");
  return out;
}
#endif

}  // namespace detail

/// Parses the bytes `b` of a 3D NRRD volume of unsigned 8-bit samples (type uchar / unsigned
/// char / uint8 / uint8_t), raw or gzip encoded, with an attached header ("NRRD000x", "key:
/// value" lines, then a blank line); `name` names it in errors. Throws InvalidInput naming the
/// file and the line or byte offset for a bad magic, a missing, repeated or unsupported field,
/// sizes that are not three whole numbers, more voxels than `limits.max_voxels` (checked before any
/// arithmetic overflows and before anything is allocated), a detached data file, and data that
/// are truncated, corrupt, longer than the sizes or followed by other bytes. A gzip stream is
/// inflated in chunks, and one too short to inflate to the declared size is refused before it is
/// read. Format: teem.sourceforge.net/nrrd/format.html. The voxel spacing comes from the
/// manifest, not from the NRRD's space directions (in Slicer's files they are in mm).
inline Volume parse_nrrd(const std::vector<std::uint8_t>& b, const std::string& name, const LoadLimits& limits = {}) {
  const std::string who = name + ": ";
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
  if (!next_line(line) || line.size() != 8 || line.rfind("NRRD000", 0) != 0 || line[7] < '1' || line[7] > '5')
    throw InvalidInput(who + "line 1: not a NRRD file (it does not start with NRRD0001 to NRRD0005)");
  std::string type, encoding;
  std::uint64_t dimension = 0;
  std::array<std::uint64_t, 3> sizes{0, 0, 0};
  std::map<std::string, std::size_t> seen;  // the fields read, and their lines
  bool blank = false;
  while (next_line(line)) {
    if (line.empty()) {
      blank = true;
      break;
    }
    if (line[0] == '#') continue;
    const std::string where = who + "line " + std::to_string(line_no) + ": ";
    if (line.find('\0') != std::string::npos) throw InvalidInput(where + "a NUL byte in the header");
    // "name: value" fields and "key:=value" pairs; a field's name holds no colon
    const auto colon = line.find(':');
    if (colon != std::string::npos && colon + 1 < line.size() && line[colon + 1] == '=') continue;
    if (colon == std::string::npos || colon + 1 >= line.size() || line[colon + 1] != ' ')
      throw InvalidInput(where + "not a field ('name: value'), a comment or a key:=value pair");
    const std::string key = detail::trim(line.substr(0, colon)), value = detail::trim(line.substr(colon + 2));
    if (key == "data file" || key == "datafile")
      throw InvalidInput(where + "detached data files are not read; save the volume with its data attached (.nrrd)");
    const bool read = key == "type" || key == "dimension" || key == "sizes" || key == "encoding";
    if (!read) continue;  // fields that do not change the samples (space, kinds, spacings, ...)
    if (seen.count(key))
      throw InvalidInput(where + "a second '" + key + "' field (the first is on line " + std::to_string(seen[key]) +
                         ")");
    seen[key] = line_no;
    if (key == "type") {
      type = value;
    } else if (key == "dimension") {
      if (!detail::parse_count(value, 16, dimension))
        throw InvalidInput(where + "dimension must be a whole number, not '" + value + "'");
    } else if (key == "sizes") {
      const std::vector<std::string> w = detail::words(value);
      // each size fits Volume's int, and their product is checked against the limit before it is formed
      const std::uint64_t max_size = std::min<std::uint64_t>(limits.max_voxels, std::numeric_limits<int>::max());
      std::uint64_t total = 1;
      bool ok = w.size() == 3;
      for (std::size_t i = 0; ok && i < 3; ++i) {
        ok = detail::parse_count(w[i], std::numeric_limits<std::uint64_t>::max(), sizes[i]) && sizes[i] > 0;
        if (ok && (sizes[i] > max_size || total > limits.max_voxels / sizes[i]))
          throw InvalidInput(where + "sizes " + value + " are more voxels than the " +
                             std::to_string(limits.max_voxels) + " a volume may have here (LoadLimits::max_voxels)");
        if (ok) total *= sizes[i];
      }
      if (!ok) throw InvalidInput(where + "sizes must be three positive whole numbers, not '" + value + "'");
    } else {
      encoding = value;
    }
  }
  if (!blank) throw InvalidInput(who + "truncated header: no blank line before the data");
  if (type != "uchar" && type != "unsigned char" && type != "uint8" && type != "uint8_t")
    throw InvalidInput(who + "type '" + type + "' is not an 8-bit unsigned label type (uchar)");
  if (dimension != 3) throw InvalidInput(who + "dimension " + std::to_string(dimension) + " is not 3");
  if (!seen.count("sizes")) throw InvalidInput(who + "no sizes field");
  const std::size_t n = std::size_t(sizes[0] * sizes[1] * sizes[2]);
  const std::string volume_size = std::to_string(sizes[0]) + " x " + std::to_string(sizes[1]) + " x " +
                                  std::to_string(sizes[2]) + " needs " + std::to_string(n) + " bytes";
  const std::size_t data = b.size() - at;
  Volume vol;
  vol.size = {int(sizes[0]), int(sizes[1]), int(sizes[2])};
  vol.data_offset = at;
  if (encoding == "raw") {
    if (data < n)
      throw InvalidInput(who + "truncated: " + volume_size + " from byte offset " + std::to_string(at) +
                         ", the file has " + std::to_string(data));
    if (data > n)
      throw InvalidInput(who + volume_size + " from byte offset " + std::to_string(at) + ", the file has " +
                         std::to_string(data - n) + " more (sizes that do not match the data)");
    vol.data.assign(b.begin() + std::ptrdiff_t(at), b.end());
  } else if (encoding == "gzip" || encoding == "gz") {
    if (n > detail::max_inflated(data))
      throw InvalidInput(who + "byte offset " + std::to_string(at) + ": " + volume_size + ", more than the " +
                         std::to_string(data) + " bytes of gzip data can inflate to");
#if defined(SINEW_WITH_ZLIB)
    vol.data = detail::gunzip(who + "byte offset " + std::to_string(at) + ": ", b.data() + at, data, n);
#else
    throw InvalidInput(who + "gzip encoding needs sinew built with zlib (SINEW_WITH_ZLIB); or save it raw");
#endif
  } else {
    throw InvalidInput(who + "encoding '" + encoding + "' is not read (raw or gzip)");
  }
  return vol;
}

/// Reads the NRRD volume at `path` (parse_nrrd); the file must be a regular file of at most
/// `limits.max_file_bytes`.
inline Volume read_nrrd(const std::filesystem::path& path, const LoadLimits& limits = {}) {
  return parse_nrrd(read_bytes(path, limits.max_file_bytes), sinew::io::detail::printable(path), limits);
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
