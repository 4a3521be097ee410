// Test helper: bytes as one gzip stream (zlib's deflate with a gzip wrapper, as teem, nibabel and
// gzip(1) write them), for the loaders' tests and the fuzz seeds.
#pragma once

#include <zlib.h>

#include <cstdint>
#include <stdexcept>
#include <vector>

namespace sinew::test {

/// `data` compressed as one gzip stream at zlib level `level`; throws std::runtime_error where zlib fails.
inline std::vector<std::uint8_t> gzip(const std::vector<std::uint8_t>& data, int level = 9) {
  std::vector<std::uint8_t> gz(compressBound(uLong(data.size())) + 32);
  z_stream z{};
  if (deflateInit2(&z, level, Z_DEFLATED, 16 + MAX_WBITS, 8, Z_DEFAULT_STRATEGY) != Z_OK)
    throw std::runtime_error("gzip: deflateInit2 failed");
  z.next_in = const_cast<Bytef*>(data.data()), z.avail_in = uInt(data.size());
  z.next_out = gz.data(), z.avail_out = uInt(gz.size());
  const int rc = deflate(&z, Z_FINISH);
  gz.resize(gz.size() - z.avail_out);
  deflateEnd(&z);
  if (rc != Z_STREAM_END) throw std::runtime_error("gzip: deflate did not finish the stream");
  return gz;
}

}  // namespace sinew::test
