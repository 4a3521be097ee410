// Whole-file reads and writes for the loaders and writers: bytes in, bytes out. Reads take only
// regular files and are bounded; writes go to a temporary name and are renamed when complete.
// Errors name the file: InvalidInput for what cannot be read, OutputError for what cannot be
// written.
#pragma once

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <system_error>
#include <vector>

#if defined(__unix__) || defined(__APPLE__)
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#define SINEW_POSIX_FILES 1
#endif

#include "sinew/core/error.hpp"

namespace sinew::io {

/// Bounds on what the loaders read from a slice stack, which is untrusted input (docs/slices.md,
/// "Limits"). A file or stack beyond one is refused with InvalidInput before anything of its size
/// is allocated.
struct LoadLimits {
  /// The most voxels of a stack, all slices together or one volume: 2^31, a 2 GiB label volume.
  std::uint64_t max_voxels = std::uint64_t(1) << 31;
  /// The most slices of a stack (the model builder keeps a table of label counts per slice).
  std::uint64_t max_slices = std::uint64_t(1) << 16;
  /// The most bytes of one image or volume file: 4 GiB.
  std::uint64_t max_file_bytes = std::uint64_t(1) << 32;
  /// The most bytes of a manifest: 16 MiB.
  std::uint64_t max_manifest_bytes = std::uint64_t(1) << 24;
  /// The range of a voxel's size along each axis [m]: a micrometre to a metre, what can describe a
  /// body (a spacing of 800 or 1e-300, a unit mistaken or a corrupt file, is refused).
  double min_spacing = 1e-6, max_spacing = 1;
  /// How far the manifest's origin may lie from the model's frame along each axis [m].
  double max_origin = 100;
};

namespace detail {

/// A path as a message shows it: a NUL byte as \0, other control bytes as \xNN.
inline std::string printable(const std::filesystem::path& path) {
  const std::string s = path.string();
  if (s.empty()) return "(an empty path)";
  std::string out;
  for (const char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (u == 0) {
      out += "\\0";
    } else if (u < 0x20 || u == 0x7f) {
      char hex[8];
      std::snprintf(hex, sizeof hex, "\\x%02x", u);
      out += hex;
    } else {
      out += c;
    }
  }
  return out;
}

/// The most bytes that `compressed` bytes of deflate data can inflate to: its longest match (258
/// bytes) in two bits, 1032 to 1, plus a block's worth (RFC 1951, 3.2.5).
inline std::uint64_t max_inflated(std::uint64_t compressed) {
  constexpr std::uint64_t ratio = 1032, slack = 1024;
  return compressed > (std::numeric_limits<std::uint64_t>::max() - slack) / ratio
             ? std::numeric_limits<std::uint64_t>::max()
             : compressed * ratio + slack;
}

}  // namespace detail

/// The bytes of the regular file at `path`, at most `max_bytes` of them. Throws InvalidInput
/// naming the path if it holds a NUL byte, does not exist, is a directory, a device, a FIFO or a
/// socket, is larger than `max_bytes`, or cannot be read. A FIFO is refused without waiting for a
/// writer, and a file that grows while it is read (/proc) is refused rather than read without end.
inline std::vector<std::uint8_t> read_bytes(const std::filesystem::path& path,
                                            std::uint64_t max_bytes = LoadLimits{}.max_file_bytes) {
  const std::string who = detail::printable(path) + ": ";
  const std::string name = path.string();
  if (name.empty()) throw InvalidInput("sinew: an empty path names no file");
  if (name.find('\0') != std::string::npos) throw InvalidInput(who + "the path holds a NUL byte");
  auto too_large = [&](std::uint64_t size) {
    return InvalidInput(who + std::to_string(size) + " bytes, more than the " + std::to_string(max_bytes) +
                        " bytes a file may have here (LoadLimits)");
  };
#if defined(SINEW_POSIX_FILES)
  // open without blocking (a FIFO with no writer), then ask the open file what it is
  const int fd = ::open(name.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
  if (fd < 0) throw InvalidInput(who + "cannot open for reading (" + std::strerror(errno) + ")");
  struct Close {
    int fd;
    ~Close() { ::close(fd); }
  } close_at_exit{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0) throw InvalidInput(who + "cannot read (" + std::strerror(errno) + ")");
  if (S_ISDIR(st.st_mode)) throw InvalidInput(who + "is a directory, not a file");
  if (!S_ISREG(st.st_mode))
    throw InvalidInput(who + "is not a regular file (a device, FIFO or socket); only regular files are read");
  const auto size = static_cast<std::uint64_t>(st.st_size);
  if (size > max_bytes) throw too_large(size);
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(size));
  std::size_t got = 0;
  while (got < bytes.size()) {
    const ::ssize_t r = ::read(fd, bytes.data() + got, bytes.size() - got);
    if (r < 0 && (errno == EINTR || errno == EAGAIN)) continue;
    if (r < 0) throw InvalidInput(who + "read error (" + std::strerror(errno) + ")");
    if (r == 0) throw InvalidInput(who + "the file shrank while it was read");
    got += static_cast<std::size_t>(r);
  }
  std::uint8_t more = 0;
  if (::read(fd, &more, 1) > 0) throw InvalidInput(who + "the file grew while it was read");
  return bytes;
#else
  std::error_code ec;
  const std::filesystem::file_status status = std::filesystem::status(path, ec);
  if (ec) throw InvalidInput(who + "cannot open for reading (" + ec.message() + ")");
  if (std::filesystem::is_directory(status)) throw InvalidInput(who + "is a directory, not a file");
  if (!std::filesystem::is_regular_file(status))
    throw InvalidInput(who + "is not a regular file (a device, FIFO or socket); only regular files are read");
  const std::uint64_t size = std::filesystem::file_size(path, ec);
  if (ec) throw InvalidInput(who + "cannot read (" + ec.message() + ")");
  if (size > max_bytes) throw too_large(size);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InvalidInput(who + "cannot open for reading");
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(size));
  in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(size));
  if (static_cast<std::uint64_t>(in.gcount()) != size) throw InvalidInput(who + "the file shrank while it was read");
  if (in.peek() != std::char_traits<char>::eof()) throw InvalidInput(who + "the file grew while it was read");
  return bytes;
#endif
}

/// Writes `bytes` to `path` by way of a temporary file in the same folder, renamed when it is
/// complete, so that an interrupted write never leaves a file that looks whole. Throws
/// OutputError naming the file if it cannot be written; the temporary file is removed then.
inline void write_bytes(const std::filesystem::path& path, const std::vector<std::uint8_t>& bytes) {
  const std::filesystem::path tmp = path.string() + ".partial";
  const std::string who = detail::printable(path) + ": ";
  if (path.string().find('\0') != std::string::npos) throw OutputError(who + "the path holds a NUL byte");
  std::error_code ec;
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw OutputError(who + "cannot open for writing (" + std::strerror(errno) + ")");
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) {
      std::filesystem::remove(tmp, ec);
      throw OutputError(who + "write error (" + std::strerror(errno) + ")");
    }
  }
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw OutputError(who + "cannot replace the file (" + ec.message() + ")");
  }
}

}  // namespace sinew::io
