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
target_link_libraries(stress PRIVATE sinew::sinew sinew_warnings benchmark::benchmark)
target_compile_options(stress PRIVATE -O3 -march=native $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)

# bench_bullet's sinew scene stepped a given number of times, for callgrind
# (benchmarks/callgrind_skin.sh); it needs no Bullet
add_executable(skin_steps peer/skin_steps.cpp)
target_link_libraries(skin_steps PRIVATE sinew::sinew sinew_warnings)
target_compile_options(skin_steps PRIVATE -O3 -march=${SINEW_BENCH_ARCH} $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)

# a peer side by side: Bullet's soft body on sinew's lattice, only where Debian's libbullet-dev
# is installed (benchmarks/run.sh installs it)
find_package(Bullet CONFIG QUIET)
if(BULLET_FOUND)
  add_executable(bench_bullet peer/bench_bullet.cpp)
  target_include_directories(bench_bullet SYSTEM PRIVATE ${BULLET_ROOT_DIR}/${BULLET_INCLUDE_DIR})
  target_link_directories(bench_bullet PRIVATE ${BULLET_ROOT_DIR}/${BULLET_LIBRARY_DIRS})
  target_compile_definitions(bench_bullet PRIVATE ${BULLET_DEFINITIONS})
  target_link_libraries(bench_bullet PRIVATE sinew::sinew sinew_warnings benchmark::benchmark
    BulletSoftBody BulletDynamics BulletCollision LinearMath)
  target_compile_options(bench_bullet PRIVATE -O3 -march=${SINEW_BENCH_ARCH} $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
else()
  message(STATUS "sinew: Bullet not found; bench_bullet is not built (apt install libbullet-dev)")
endif()

# the kernels on a GPU (benchmarks/cuda), where nvcc is found; it runs only where a GPU is
if(SINEW_CUDA)
  add_executable(bench_cuda cuda/bench_cuda.cu)
  target_link_libraries(bench_cuda PRIVATE sinew::cuda benchmark::benchmark)
  target_compile_options(bench_cuda PRIVATE $<$<COMPILE_LANGUAGE:CUDA>:-O3>)
endif()
