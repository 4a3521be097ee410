// tests/cuda's checks with host memory in place of the GPU's and every loop run backwards: the
// harness (copies, pointers, launches, tolerances) is checked where no GPU is, and the kernels'
// results shown independent of the order of their indices.
#include <sinew/exec/reduce.hpp>
#include <sinew/exec/serial.hpp>

namespace emulated {
/// Runs i = n - 1 down to 0.
struct Backwards {};
template <class K>
void for_each(const Backwards&, sinew::index n, const K& k) {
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
  static constexpr bool same_arithmetic = true;  ///< the CPU's kernels, sums in the CPU's order
};
inline const TestDevice& test_device() {
  static const TestDevice d{};
  return d;
}

#include "cases.hpp"
