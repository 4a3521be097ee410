find_package(benchmark REQUIRED)

# one binary per layer; benchmarks/ mirrors include/sinew/
foreach(src IN ITEMS exec/bench_exec.cpp kernels/bench_spring.cpp integrate/bench_update.cpp tissue/bench_tissue.cpp
                    collide/bench_collide.cpp scene/bench_scene.cpp)
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE sinew::sinew sinew_warnings benchmark::benchmark)
  # -Wno-maybe-uninitialized: GCC 12's false positive inside avx512fintrin.h for Eigen's code
  target_compile_options(${name} PRIVATE -O3 -march=native $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
endforeach()
