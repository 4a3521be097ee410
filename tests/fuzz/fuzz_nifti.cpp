// libFuzzer harness: NIfTI-1 label maps. The input is read twice: as given (the seeds are .nii and
// .nii.gz files, whose headers, voxels and streams the fuzzer changes), and compressed by the
// harness as a .nii.gz (a valid stream around whatever header and voxels the input holds).
#include <zlib.h>

#include <sinew/io/nifti.hpp>

#include "harness.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // small limits keep each run quick; the bounds are the same code at any limit
  sinew::io::LoadLimits limits;
  limits.max_voxels = std::uint64_t(1) << 22;
  limits.max_file_bytes = std::uint64_t(1) << 24;
  const std::vector<std::uint8_t> file = sinew::fuzz::bytes(data, size);
  std::vector<sinew::io::Volume> read;
  sinew::fuzz::guarded([&] { read.push_back(sinew::io::parse_nifti(file, "fuzz.nii", limits)); });
  uLongf n = compressBound(uLong(size)) + 32;
  std::vector<std::uint8_t> gz(n);
  z_stream z{};
  if (deflateInit2(&z, 6, Z_DEFLATED, 16 + MAX_WBITS, 8, Z_DEFAULT_STRATEGY) != Z_OK) return 0;
  z.next_in = const_cast<Bytef*>(data), z.avail_in = uInt(size);
  z.next_out = gz.data(), z.avail_out = uInt(gz.size());
  const int rc = deflate(&z, Z_FINISH);
  gz.resize(gz.size() - z.avail_out);
  deflateEnd(&z);
  if (rc != Z_STREAM_END) return 0;
  sinew::fuzz::guarded([&] {
    const sinew::io::Volume v = sinew::io::parse_nifti(gz, "fuzz.nii.gz", limits);
    // a plain file that loads loads the same compressed, and one that is refused is refused
    if (read.size() != 1 || v.data != read[0].data || v.size != read[0].size) std::abort();
  });
  return 0;
}
