// tests/cuda's checks with host memory in place of the GPU's and every loop run backwards: the
// harness (copies, pointers, launches, tolerances) is checked where no GPU is, and the kernels'
// results shown independent of the order of their indices. Built with SINEW_TEST_FUSED (and
// -mfma -ffp-contract=fast) the device side's arithmetic is fused as a GPU's is, while the CPU
// side's knee runs (knee_state.cpp) are not: the scene check then holds to its GPU tolerance.
#if defined(SINEW_TEST_FUSED)
#define CATCH_CONFIG_RUNNER
#endif
#include <cstdio>

#include <sinew/exec/reduce.hpp>
#include <sinew/exec/serial.hpp>

namespace emulated {
/// Runs i = n - 1 down to 0, with subnormal numbers flushed where the kernel asks for it, as a
/// host policy runs it (sinew::detail::FlushSubnormals): the CPU's arithmetic.
struct Backwards {};
template <class K>
void for_each(const Backwards&, sinew::index n, const K& k) {
  [[maybe_unused]] const sinew::detail::FlushSubnormals<sinew::detail::flushes_subnormals_v<K>> modes;
  for (sinew::index i = n - 1; i >= 0; --i) k(i);
}
template <class T, class F>
T reduce(const Backwards&, sinew::index n, T zero, const F& f) {
  return sinew::reduce(sinew::Serial{}, n, zero, f);
}
}  // namespace emulated

#include "kernel_checks.hpp"

/// Host memory in the device's place.
struct TestDevice : sinew::HostDevice<emulated::Backwards> {
#if defined(SINEW_TEST_FUSED)
  static constexpr bool same_arithmetic = false;  ///< fused multiply-adds where the CPU side rounds twice
#else
  static constexpr bool same_arithmetic = true;  ///< the CPU's kernels, sums in the CPU's order
#endif
};
inline const TestDevice& test_device() {
  static const TestDevice d{};
  return d;
}

#include "cases.hpp"

#if defined(SINEW_TEST_FUSED)
int main(int argc, char** argv) {
  if (!__builtin_cpu_supports("fma")) {
    std::printf("SKIPPED: this CPU has no fused multiply-add, which this build's device side uses\n");
    return 77;
  }
  return Catch::Session().run(argc, argv);
}
#endif
