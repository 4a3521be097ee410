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

# --- install and export, for find_package(sinew CONFIG) ---
install(TARGETS sinew EXPORT sinewTargets)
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
  target_compile_options(sinew_warnings INTERFACE -Wall -Wextra -Wpedantic -Werror=return-type)
endif()

if(SINEW_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(SINEW_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SINEW_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
