// libFuzzer harness: gzip-encoded NRRD volumes. The input is read twice: as given (the seeds are
// gzip NRRDs, whose streams the fuzzer corrupts), and as sizes and samples that the harness
// compresses itself (a valid stream whose length disagrees with the sizes).
#include <zlib.h>

#include <sinew/io/nrrd.hpp>

#include "harness.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  sinew::fuzz::guarded([&] { sinew::io::parse_nrrd(sinew::fuzz::bytes(data, size), "fuzz.nrrd"); });
  if (size < 3) return 0;
  // three sizes from the first bytes (0 included: refused), the rest as samples
  const std::string header = "NRRD0004\ntype: uchar\ndimension: 3\nsizes: " + std::to_string(data[0]) + " " +
                             std::to_string(data[1]) + " " + std::to_string(data[2] % 8) + "\nencoding: gzip\n\n";
  std::vector<std::uint8_t> file(header.begin(), header.end());
  uLongf n = compressBound(uLong(size - 3)) + 32;
  std::vector<std::uint8_t> gz(n);
  z_stream z{};
  if (deflateInit2(&z, 6, Z_DEFLATED, 16 + MAX_WBITS, 8, Z_DEFAULT_STRATEGY) != Z_OK) return 0;
  z.next_in = const_cast<Bytef*>(data + 3), z.avail_in = uInt(size - 3);
  z.next_out = gz.data(), z.avail_out = uInt(gz.size());
  const int rc = deflate(&z, Z_FINISH);
  gz.resize(gz.size() - z.avail_out);
  deflateEnd(&z);
  if (rc != Z_STREAM_END) return 0;
  file.insert(file.end(), gz.begin(), gz.end());
  sinew::fuzz::guarded([&] {
    const sinew::io::Volume v = sinew::io::parse_nrrd(file, "fuzz-compressed.nrrd");
    // a volume that loads is exactly the samples
    if (v.data.size() != size - 3 || !std::equal(v.data.begin(), v.data.end(), data + 3)) std::abort();
  });
  return 0;
}
