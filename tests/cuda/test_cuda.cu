// tests/cuda's checks on a GPU: each kernel in a CPU loop and in a CUDA launch (the Cuda policy,
// DeviceBuffer) on the same input, compared within the tolerances derived in kernel_checks.hpp.
// Where no GPU can run kernels, the program says why and exits 77, which ctest reports as
// skipped (SKIP_RETURN_CODE), not passed.
#define CATCH_CONFIG_RUNNER
#include <cstdio>
#include <string>

#include <sinew/exec/cuda.hpp>

#include "kernel_checks.hpp"

/// The GPU, through the Cuda policy.
struct TestDevice : sinew::CudaDevice {
  static constexpr bool same_arithmetic = false;  ///< another compiler's roundings (fused multiply-adds)
};
inline const TestDevice& test_device() {
  static const TestDevice d{};
  return d;
}

#include "cases.hpp"

int main(int argc, char** argv) {
  std::string why;
  if (!sinew::cuda_device_available(&why)) {
    std::printf("SKIPPED: no GPU to run the CUDA kernel tests on: %s\n", why.c_str());
    return 77;
  }
  std::printf("device: %s\n", sinew::cuda_device_name().c_str());
  return Catch::Session().run(argc, argv);
}
