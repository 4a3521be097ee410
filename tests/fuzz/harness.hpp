// What every fuzz harness shares: the input as bytes, and the rule that nothing but a sinew::Error
// escapes from a loader (any other exception, a crash or a sanitizer report is a finding).
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <vector>

#include <sinew/core/error.hpp>

namespace sinew::fuzz {

/// Runs `f`; a sinew::Error is the loader refusing the input (printed where SINEW_FUZZ_SHOW is
/// set), anything else aborts the run.
template <class F>
void guarded(const F& f) {
  try {
    f();
  } catch (const sinew::Error& e) {
    static const bool show = std::getenv("SINEW_FUZZ_SHOW") != nullptr;
    if (show) std::fprintf(stderr, "refused: %s\n", e.what());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz: an exception that is not a sinew::Error escaped: %s\n", e.what());
    std::abort();
  } catch (...) {
    std::fprintf(stderr, "fuzz: a non-standard exception escaped\n");
    std::abort();
  }
}

inline std::vector<std::uint8_t> bytes(const std::uint8_t* data, std::size_t size) {
  return std::vector<std::uint8_t>(data, data + size);
}

}  // namespace sinew::fuzz
