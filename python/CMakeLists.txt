# The Python module `sinew` (module.cpp, docs/python.md), built with Debian's pybind11-dev against
# Debian's /usr/bin/python3 where both are found, into <build>/python/ (the folder to put on
# PYTHONPATH); with the tests, its pytest suite (tests/python) runs as a test.
find_program(SINEW_DEBIAN_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(SINEW_DEBIAN_PYTHON AND NOT DEFINED Python_EXECUTABLE)
  set(Python_EXECUTABLE ${SINEW_DEBIAN_PYTHON})
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 2.10 CONFIG QUIET)
if(NOT pybind11_FOUND)
  message(STATUS "sinew: pybind11 not found; the Python module is not built (apt install pybind11-dev python3-dev)")
  return()
endif()
# NO_EXTRAS: no link-time optimisation, which inlines and contracts differently from the example's
# build and so moves the last digits of values that are round-off (the fat's energy at rest)
pybind11_add_module(sinew_python NO_EXTRAS module.cpp)
set_target_properties(sinew_python PROPERTIES OUTPUT_NAME sinew LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python)
target_link_libraries(sinew_python PRIVATE sinew::sinew)
target_compile_definitions(sinew_python PRIVATE SINEW_VERSION_STRING="${PROJECT_VERSION}")
if(TARGET sinew_warnings)
  target_link_libraries(sinew_python PRIVATE sinew_warnings)
endif()
# the flags of the examples (examples/CMakeLists.txt), so that a knee stepped from Python is the
# knee_flexion example's to the last digit
option(SINEW_PYTHON_NATIVE "Build the Python module with -O3 -march=native, as the examples" ON)
include(CheckCXXCompilerFlag)
check_cxx_compiler_flag(-march=native SINEW_HAVE_MARCH_NATIVE)
if(SINEW_PYTHON_NATIVE AND SINEW_HAVE_MARCH_NATIVE)
  target_compile_options(sinew_python PRIVATE -O3 -march=native $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
endif()

if(SINEW_BUILD_TESTS)
  set(pytest_name "python: the module's tests pass under pytest (tests/python)")
  execute_process(COMMAND ${Python_EXECUTABLE} -c "import pytest, numpy" RESULT_VARIABLE no_pytest OUTPUT_QUIET ERROR_QUIET)
  if(no_pytest EQUAL 0)
    set(example "")
    if(TARGET knee_flexion)
      set(example KNEE_FLEXION=$<TARGET_FILE:knee_flexion>)
    endif()
    add_test(NAME ${pytest_name}
      COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${PROJECT_BINARY_DIR}/python ${example}
        SINEW_SOURCE=${PROJECT_SOURCE_DIR} ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider
        ${PROJECT_SOURCE_DIR}/tests/python
      WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  else()
    add_test(NAME ${pytest_name} COMMAND sh -c "echo 'SKIP: no pytest or numpy for ${Python_EXECUTABLE} (apt install python3-pytest python3-numpy)'; exit 77")
    set_tests_properties(${pytest_name} PROPERTIES SKIP_RETURN_CODE 77)
  endif()
endif()
