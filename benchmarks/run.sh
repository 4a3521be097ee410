#!/usr/bin/env bash
# Builds the benchmarks and runs them, writing Google Benchmark JSON (medians of 5 runs) to
# docs/data/<binary>.json. Usage: benchmarks/run.sh [binary ...]   (default: all of them)
set -euo pipefail
cd "$(dirname "$0")/.."
all=(bench_exec bench_spring bench_update bench_tissue bench_collide bench_scene bench_knee_size bench_precision bench_bullet)
selected=("$@")
[[ ${#selected[@]} -gt 0 ]] || selected=("${all[@]}")
for b in "${selected[@]}"; do
  [[ " ${all[*]} " == *" $b "* ]] || { echo "run.sh: no benchmark binary '$b' (one of: ${all[*]})" >&2; exit 2; }
done
bash scripts/setup.sh --bench
cmake -S . -B build-bench -DCMAKE_BUILD_TYPE=Release -DSINEW_BUILD_TESTS=OFF -DSINEW_BUILD_EXAMPLES=OFF \
  -DSINEW_CHECK_HEADERS=OFF -DSINEW_BUILD_BENCHMARKS=ON
cmake --build build-bench -j "$(nproc)"
mkdir -p docs/data
for b in "${selected[@]}"; do
  ./build-bench/benchmarks/$b --benchmark_repetitions=5 --benchmark_report_aggregates_only=true \
    --benchmark_min_time=0.2 --benchmark_out=docs/data/$b.json --benchmark_out_format=json
done
