// libFuzzer harness: PNG slices (libpng's row API with no transform).
#include <sinew/io/png.hpp>

#include "harness.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  sinew::fuzz::guarded([&] { sinew::io::parse_png(sinew::fuzz::bytes(data, size), "fuzz.png"); });
  return 0;
}
