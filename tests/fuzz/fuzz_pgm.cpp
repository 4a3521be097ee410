// libFuzzer harness: binary PGM slices.
#include <sinew/io/pgm.hpp>

#include "harness.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  sinew::fuzz::guarded([&] { sinew::io::parse_pgm(sinew::fuzz::bytes(data, size), "fuzz.pgm"); });
  return 0;
}
