#!/usr/bin/env bash
# The Quick start's two commands:
#   scripts/dev.sh knee   set up, build, run the knee flexion (writes out/knee/)
#   scripts/dev.sh test   set up, build, run every test, then again under ASan and UBSan; with
#                         Clang, the fuzz harnesses 30 s each and the OpenMP tests under TSan
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=$(nproc 2>/dev/null || echo 2)

case "${1:-}" in
  knee)
    shift
    bash scripts/setup.sh
    cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DSINEW_BUILD_TESTS=OFF -DSINEW_BUILD_BENCHMARKS=OFF -DSINEW_BUILD_PYTHON=OFF \
      -DSINEW_CHECK_HEADERS=OFF -DSINEW_WITH_CUDA=OFF
    cmake --build build -j "$jobs" --target knee_flexion
    ./build/examples/knee_flexion --out out/knee "$@"
    ;;
  test)
    bash scripts/setup.sh --test
    # release build: tests, examples, benchmarks, header checks
    cmake -S . -B build-test -DCMAKE_BUILD_TYPE=Release -DSINEW_BUILD_TESTS=ON -DSINEW_BUILD_BENCHMARKS=ON \
      -DSINEW_BUILD_EXAMPLES=ON -DSINEW_CHECK_HEADERS=ON
    cmake --build build-test -j "$jobs"
    ctest --test-dir build-test -j "$jobs" --output-on-failure
    ./build-test/examples/custom_integrator
    # the consumer example: install, then find_package(sinew) from a separate project
    cmake --install build-test --prefix build-test/prefix >/dev/null
    cmake -S examples/consumer -B build-test/consumer -DCMAKE_PREFIX_PATH="$PWD/build-test/prefix"
    cmake --build build-test/consumer -j "$jobs"
    ./build-test/consumer/consumer
    cmake -S examples/consumer -B build-test/consumer-subdir -DCONSUMER_SINEW_SOURCE="$PWD"
    cmake --build build-test/consumer-subdir -j "$jobs" --target consumer
    ./build-test/consumer-subdir/consumer
    # sanitizers: AddressSanitizer and UndefinedBehaviorSanitizer over the same tests
    cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=Debug -DSINEW_BUILD_TESTS=ON -DSINEW_BUILD_BENCHMARKS=OFF \
      -DSINEW_BUILD_EXAMPLES=OFF -DSINEW_BUILD_PYTHON=OFF -DSINEW_CHECK_HEADERS=OFF -DSINEW_WITH_CUDA=OFF \
      -DCMAKE_CXX_FLAGS="-O1 -g -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer"
    cmake --build build-asan -j "$jobs"
    ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
      ctest --test-dir build-asan -j "$jobs" --output-on-failure -E "compile-fail|format|clang"
    if command -v clang++ >/dev/null 2>&1; then
      # the loaders' libFuzzer harnesses under ASan and UBSan, 30 s each (docs/reliability.md)
      cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_COMPILER=clang++ -DSINEW_FUZZ=ON \
        -DSINEW_BUILD_EXAMPLES=OFF -DSINEW_BUILD_PYTHON=OFF -DSINEW_BUILD_BENCHMARKS=OFF -DSINEW_CHECK_HEADERS=OFF -DSINEW_WITH_CUDA=OFF
      cmake --build build-fuzz -j "$jobs"
      ctest --test-dir build-fuzz -j "$jobs" --output-on-failure --no-tests=error
      # the OpenMP tests under ThreadSanitizer, with LLVM's libomp and its Archer tool, which gives
      # TSan OpenMP's synchronisation (test_allocation replaces operator new, as TSan's runtime does)
      omp_tests=(test_exec test_scene test_shape_matching_skin test_knee)
      cmake -S . -B build-tsan -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_COMPILER=clang++ -DSINEW_BUILD_TESTS=ON \
        -DSINEW_BUILD_BENCHMARKS=OFF -DSINEW_BUILD_EXAMPLES=OFF -DSINEW_BUILD_PYTHON=OFF -DSINEW_CHECK_HEADERS=OFF -DSINEW_WITH_CUDA=OFF \
        -DCMAKE_CXX_FLAGS="-O1 -g -fsanitize=thread"
      cmake --build build-tsan -j "$jobs" --target "${omp_tests[@]}"
      archer="$(dirname "$(readlink -f "$(command -v clang++)")")/../lib/libarcher.so"
      OMP_TOOL_LIBRARIES="$archer" TSAN_OPTIONS="ignore_noninstrumented_modules=1 halt_on_error=1" \
        ctest --test-dir build-tsan -j "$jobs" --output-on-failure --no-tests=error -R "^($(IFS='|'; echo "${omp_tests[*]}")):"
    else
      echo "dev.sh: clang++ not found: the fuzz and ThreadSanitizer runs are left out"
    fi
    ;;
  *)
    echo "usage: scripts/dev.sh knee [knee_flexion options] | scripts/dev.sh test" >&2
    exit 2
    ;;
esac
