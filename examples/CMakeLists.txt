# The examples run long simulations, so they are built for this machine's instruction set (as the
# benchmarks are); SINEW_EXAMPLES_NATIVE=OFF builds them for the compiler's default target.
option(SINEW_EXAMPLES_NATIVE "Build the examples with -march=native" ON)
include(CheckCXXCompilerFlag)
check_cxx_compiler_flag(-march=native SINEW_HAVE_MARCH_NATIVE)

add_executable(knee_flexion knee_flexion/main.cpp)
target_link_libraries(knee_flexion PRIVATE sinew::sinew sinew_warnings)
if(SINEW_EXAMPLES_NATIVE AND SINEW_HAVE_MARCH_NATIVE)
  # GCC 12 warns maybe-uninitialized inside its own avx512fintrin.h for Eigen's code (a false
  # positive of the header's intrinsics, not ours)
  target_compile_options(knee_flexion PRIVATE -O3 -march=native $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
endif()

add_executable(custom_integrator custom_integrator/main.cpp)
target_link_libraries(custom_integrator PRIVATE sinew::sinew sinew_warnings)
