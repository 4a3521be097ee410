// libFuzzer harness: NRRD volumes as given (the seeds are raw-encoded: header and sizes against
// the data).
#include <sinew/io/nrrd.hpp>

#include "harness.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  sinew::fuzz::guarded([&] { sinew::io::parse_nrrd(sinew::fuzz::bytes(data, size), "fuzz.nrrd"); });
  return 0;
}
