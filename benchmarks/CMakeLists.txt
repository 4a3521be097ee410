find_package(benchmark REQUIRED)
# callgrind faults on AVX-512: benchmarks/callgrind_precision.sh builds with SINEW_BENCH_ARCH=x86-64-v3
set(SINEW_BENCH_ARCH native CACHE STRING "The -march of the benchmark binaries")

# one binary per layer; benchmarks/ mirrors include/sinew/
foreach(src IN ITEMS exec/bench_exec.cpp kernels/bench_spring.cpp integrate/bench_update.cpp tissue/bench_tissue.cpp
                    collide/bench_collide.cpp scene/bench_scene.cpp scene/bench_knee_size.cpp
                    integrate/bench_precision.cpp)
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

# a peer for the Hill muscle: the same one-hinge knee under MuJoCo's muscle actuators and under
# HillContraction<MuJoCoCurves>, only where Debian's libmujoco-dev is installed (scripts/setup.sh
# --test and --bench install it); its check runs as a test
# (the header and library alone: Debian 12's mujocoConfig.cmake names /usr/include/libqhull_r, which
# only libqhull-dev provides, and CMake refuses the imported target without it)
find_path(SINEW_MUJOCO_INCLUDE mujoco/mujoco.h)
find_library(SINEW_MUJOCO_LIBRARY mujoco)
if(SINEW_MUJOCO_INCLUDE AND SINEW_MUJOCO_LIBRARY)
  add_executable(mujoco_knee peer/mujoco_knee.cpp)
  target_include_directories(mujoco_knee SYSTEM PRIVATE ${SINEW_MUJOCO_INCLUDE})
  target_link_libraries(mujoco_knee PRIVATE sinew::sinew sinew_warnings ${SINEW_MUJOCO_LIBRARY})
  target_compile_options(mujoco_knee PRIVATE -O2)
  if(SINEW_BUILD_TESTS)
    add_test(NAME "peer: the knee under sinew's Hill muscle keeps within 0.5 degrees of MuJoCo's over 1 s"
      COMMAND mujoco_knee --check 0.5)
  endif()
else()
  message(STATUS "sinew: MuJoCo not found; mujoco_knee is not built (apt install libmujoco-dev)")
endif()

# the kernels on a GPU (benchmarks/cuda), where nvcc is found; it runs only where a GPU is
if(SINEW_CUDA)
  add_executable(bench_cuda cuda/bench_cuda.cu)
  target_link_libraries(bench_cuda PRIVATE sinew::cuda benchmark::benchmark)
  target_compile_options(bench_cuda PRIVATE $<$<COMPILE_LANGUAGE:CUDA>:-O3>)
endif()
