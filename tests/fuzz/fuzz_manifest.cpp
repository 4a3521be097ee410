// libFuzzer harness: the slice-stack manifest's parser (docs/slices.md).
#include <sinew/io/slice_stack.hpp>

#include "harness.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  sinew::fuzz::guarded(
      [&] { sinew::io::parse_manifest(std::string(reinterpret_cast<const char*>(data), size), "fuzz/manifest.txt"); });
  return 0;
}
