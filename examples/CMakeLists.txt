# The examples run long simulations, so they are built for this machine's instruction set (as the
# benchmarks are); SINEW_EXAMPLES_NATIVE=OFF builds them for the compiler's default target.
option(SINEW_EXAMPLES_NATIVE "Build the examples with -march=native" ON)
include(CheckCXXCompilerFlag)
check_cxx_compiler_flag(-march=native SINEW_HAVE_MARCH_NATIVE)

add_executable(knee_flexion knee_flexion/main.cpp)
target_link_libraries(knee_flexion PRIVATE sinew::sinew sinew_warnings)
if(SINEW_EXAMPLES_NATIVE AND SINEW_HAVE_MARCH_NATIVE)
  target_compile_options(knee_flexion PRIVATE -O3 -march=native)
endif()

add_executable(custom_integrator custom_integrator/main.cpp)
target_link_libraries(custom_integrator PRIVATE sinew::sinew sinew_warnings)
