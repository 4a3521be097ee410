cmake_minimum_required(VERSION 3.25)
project(sinew VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Header-only C++17 library: limb motion from muscle contraction, with soft tissue")

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# --- the library: one INTERFACE target ---
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenMP COMPONENTS CXX)

add_library(sinew INTERFACE)
add_library(sinew::sinew ALIAS sinew)
target_compile_features(sinew INTERFACE cxx_std_17)
target_include_directories(sinew INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(sinew INTERFACE Eigen3::Eigen)
# sqrt sets errno by default, which keeps GCC from vectorizing the tissue kernels; sinew never
# reads errno (docs/architecture.md, "Vectorization")
option(SINEW_NO_MATH_ERRNO "Compile users of sinew::sinew with -fno-math-errno" ON)
if(SINEW_NO_MATH_ERRNO)
  target_compile_options(sinew INTERFACE $<$<COMPILE_LANG_AND_ID:CXX,GNU,Clang>:-fno-math-errno>)
endif()
# Clang warns at every marked loop (SINEW_SIMD_LOOP) that it does not vectorise: the passes whose
# kernel has a run-time trip count inside (a fit's iteration count, a gather's entry count) or
# scatters by index, which are meant to run as scalar loops (docs/architecture.md, "Vectorization")
target_compile_options(sinew INTERFACE $<$<COMPILE_LANG_AND_ID:CXX,Clang>:-Wno-pass-failed>)
option(SINEW_USE_OPENMP "Link sinew::sinew to OpenMP where it is found" ON)
set(SINEW_CONFIG_DEPENDENCIES "")
if(SINEW_USE_OPENMP AND OpenMP_CXX_FOUND)
  target_link_libraries(sinew INTERFACE OpenMP::OpenMP_CXX)
  set(SINEW_CONFIG_DEPENDENCIES "find_dependency(OpenMP COMPONENTS CXX)")
endif()

# optional libraries: each links sinew::sinew to <target> and defines <option> where found
function(sinew_optional_dependency package target option_name doc)
  find_package(${package})
  option(${option_name} "${doc}" ON)
  if(${option_name} AND ${package}_FOUND)
    target_link_libraries(sinew INTERFACE ${target})
    target_compile_definitions(sinew INTERFACE ${option_name})
    set(SINEW_CONFIG_DEPENDENCIES "${SINEW_CONFIG_DEPENDENCIES}\nfind_dependency(${package})" PARENT_SCOPE)
  endif()
endfunction()
# gzip-encoded NRRD volumes (3D Slicer's default) need zlib, PNG slices libpng; raw NRRD and
# PGM need neither
sinew_optional_dependency(ZLIB ZLIB::ZLIB SINEW_WITH_ZLIB "Read gzip-encoded NRRD volumes (links zlib where found)")
sinew_optional_dependency(PNG PNG::PNG SINEW_WITH_PNG "Read PNG slices (links libpng where found)")

# the Cuda execution policy (sinew/exec/cuda.hpp) is for nvcc: sinew::cuda adds the CUDA runtime
# and nvcc's flags to sinew::sinew, where a CUDA compiler is found; nothing else needs it
include(CheckLanguage)
option(SINEW_WITH_CUDA "Offer sinew::cuda, and build the CUDA tests and benchmark, where nvcc is found" ON)
set(SINEW_CUDA OFF)
if(SINEW_WITH_CUDA)
  check_language(CUDA)
  if(CMAKE_CUDA_COMPILER)
    # sm_90 (H100, H200) with its PTX, which newer cards compile at load time
    if(NOT DEFINED CMAKE_CUDA_ARCHITECTURES)
      set(CMAKE_CUDA_ARCHITECTURES 90)
    endif()
    enable_language(CUDA)
    find_package(CUDAToolkit REQUIRED)
    set(SINEW_CUDA ON)
    add_library(sinew_cuda INTERFACE)
    add_library(sinew::cuda ALIAS sinew_cuda)
    set_target_properties(sinew_cuda PROPERTIES EXPORT_NAME cuda)
    target_link_libraries(sinew_cuda INTERFACE sinew CUDA::cudart)
    target_compile_features(sinew_cuda INTERFACE cuda_std_17)
    # Eigen's constexpr functions in device code; 20012: Eigen's defaulted __host__ __device__ members
    target_compile_options(sinew_cuda INTERFACE
      $<$<COMPILE_LANGUAGE:CUDA>:--expt-relaxed-constexpr -diag-suppress=20012>)
    message(STATUS "sinew: CUDA compiler ${CMAKE_CUDA_COMPILER} (architectures ${CMAKE_CUDA_ARCHITECTURES}); sinew::cuda offered")
  else()
    message(STATUS "sinew: no CUDA compiler found; sinew::cuda and the CUDA tests are left out")
  endif()
endif()

# --- install and export, for find_package(sinew CONFIG) ---
install(TARGETS sinew EXPORT sinewTargets)
if(SINEW_CUDA)
  # a separate export: sinewConfig.cmake loads it only where the CUDA toolkit is found
  install(TARGETS sinew_cuda EXPORT sinewCudaTargets)
  install(EXPORT sinewCudaTargets NAMESPACE sinew:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/sinew)
endif()
install(DIRECTORY include/sinew DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT sinewTargets NAMESPACE sinew:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/sinew)
configure_package_config_file(cmake/sinewConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/sinewConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/sinew)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/sinewConfigVersion.cmake
  COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/sinewConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/sinewConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/sinew)

# --- tests, benchmarks, examples: only when sinew is the top-level project ---
if(CMAKE_CURRENT_SOURCE_DIR STREQUAL CMAKE_SOURCE_DIR)
  set(top ON)
else()
  set(top OFF)
endif()
option(SINEW_BUILD_TESTS "Build sinew's tests" ${top})
option(SINEW_BUILD_BENCHMARKS "Build sinew's benchmarks" ${top})
option(SINEW_BUILD_EXAMPLES "Build sinew's examples" ${top})
option(SINEW_CHECK_HEADERS "Compile every public header on its own (and with nvcc where found)" ${top})

if(top)
  if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
    set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
  endif()
  set(CMAKE_CXX_EXTENSIONS OFF)
  add_library(sinew_warnings INTERFACE)
  target_compile_options(sinew_warnings INTERFACE $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Wpedantic -Werror=return-type>)
endif()

if(SINEW_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
option(SINEW_FUZZ "Build the loaders' libFuzzer harnesses (Clang) and run each as a timed test; nothing else" OFF)
if(SINEW_FUZZ)
  enable_testing()
  add_subdirectory(tests/fuzz)
elseif(SINEW_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SINEW_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
# the Python module (docs/python.md), where pybind11 and Python's headers are found; it goes to
# <build>/python/, and its tests run with the others
option(SINEW_BUILD_PYTHON "Build the Python module where pybind11 is found" ${top})
if(SINEW_BUILD_PYTHON AND NOT SINEW_FUZZ)
  add_subdirectory(python)
endif()
