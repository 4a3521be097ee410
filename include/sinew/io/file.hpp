// Whole-file reads and writes for the loaders: bytes in, bytes out, with errors that name the
// file, and writes that go to a temporary name and are renamed when complete.
#pragma once

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "sinew/core/error.hpp"

namespace sinew::io {

/// The bytes of the file at `path`; throws InvalidInput naming it if it cannot be read.
inline std::vector<std::uint8_t> read_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InvalidInput(path.string() + ": cannot open for reading");
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw InvalidInput(path.string() + ": read error");
  return bytes;
}

/// Writes `bytes` to `path` by way of a temporary file in the same folder, renamed when it is
/// complete, so that an interrupted write never leaves a file that looks whole.
inline void write_bytes(const std::filesystem::path& path, const std::vector<std::uint8_t>& bytes) {
  const std::filesystem::path tmp = path.string() + ".partial";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw InvalidInput(tmp.string() + ": cannot open for writing");
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) throw InvalidInput(tmp.string() + ": write error");
  }
  std::filesystem::rename(tmp, path);
}

}  // namespace sinew::io
