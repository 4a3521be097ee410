#!/usr/bin/env bash
# The GPU checks as one short run, for a machine with an NVIDIA GPU, nvcc and the project's
# packages (scripts/setup.sh --test): builds only test_cuda and bench_cuda, runs test_cuda (a
# skip, exit 77, fails this script: here it must run), then bench_cuda, whose JSON (with the
# card's name in its context) goes to ${OUT:-build-gpu}/bench_cuda.json. Not yet run on a GPU.
#   scripts/gpu_check.sh [bench_cuda's --benchmark_filter regex, default all]
set -euo pipefail
cd "$(dirname "$0")/.."
out=${OUT:-build-gpu}
filter=${1:-.}
jobs=$(nproc 2>/dev/null || echo 4)
mkdir -p "$out"
nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader || true
cmake -S . -B build-gpu -DCMAKE_BUILD_TYPE=Release -DSINEW_BUILD_TESTS=ON -DSINEW_BUILD_BENCHMARKS=ON \
  -DSINEW_BUILD_EXAMPLES=OFF -DSINEW_CHECK_HEADERS=OFF >"$out/configure.log"
cmake --build build-gpu -j "$jobs" --target test_cuda bench_cuda >"$out/build.log"
# the kernels, the integrators and a short knee DeviceScene against the CPU (tests/cuda)
./build-gpu/tests/test_cuda --durations yes 2>&1 | tee "$out/test_cuda.txt"
./build-gpu/benchmarks/bench_cuda --benchmark_filter="$filter" --benchmark_repetitions=3 \
  --benchmark_report_aggregates_only=true --benchmark_out="$out/bench_cuda.json" --benchmark_out_format=json
