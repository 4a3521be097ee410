find_package(benchmark REQUIRED)
# callgrind faults on AVX-512: benchmarks/callgrind_precision.sh builds with SINEW_BENCH_ARCH=x86-64-v3
set(SINEW_BENCH_ARCH native CACHE STRING "The -march of the benchmark binaries")

# one binary per layer; benchmarks/ mirrors include/sinew/
foreach(src IN ITEMS exec/bench_exec.cpp kernels/bench_spring.cpp integrate/bench_update.cpp tissue/bench_tissue.cpp
                    collide/bench_collide.cpp scene/bench_scene.cpp integrate/bench_precision.cpp)
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE sinew::sinew sinew_warnings benchmark::benchmark)
  # -Wno-maybe-uninitialized: GCC 12's false positive inside avx512fintrin.h for Eigen's code
  target_compile_options(${name} PRIVATE -O3 -march=${SINEW_BENCH_ARCH} $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
endforeach()

# the stability stress (not a Google Benchmark: it prints its tables; docs/benchmarks.md)
add_executable(stress scene/stress.cpp)
target_link_libraries(stress PRIVATE sinew::sinew sinew_warnings)
target_compile_options(stress PRIVATE -O3 -march=native $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
