#!/usr/bin/env bash
# Builds the benchmarks and runs each one, writing Google Benchmark JSON (medians of 5 runs)
# to docs/data/. Usage: benchmarks/run.sh [benchmark-name-regex]
set -euo pipefail
cd "$(dirname "$0")/.."
filter="${1:-.}"
bash scripts/setup.sh
cmake -S . -B build-bench -DCMAKE_BUILD_TYPE=Release -DSINEW_BUILD_TESTS=OFF -DSINEW_BUILD_EXAMPLES=OFF \
  -DSINEW_CHECK_HEADERS=OFF -DSINEW_BUILD_BENCHMARKS=ON
cmake --build build-bench -j "$(nproc)"
mkdir -p docs/data
for b in bench_exec bench_spring bench_update bench_tissue bench_collide bench_scene; do
  ./build-bench/benchmarks/$b --benchmark_filter="$filter" --benchmark_repetitions=5 \
    --benchmark_report_aggregates_only=true --benchmark_min_time=0.2 \
    --benchmark_out=docs/data/$b.json --benchmark_out_format=json
done
