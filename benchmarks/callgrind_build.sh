#!/usr/bin/env bash
# Builds the benchmark target TARGET for callgrind in build-callgrind/: callgrind faults on AVX-512,
# so the binaries there are built for x86-64-v3. The set-up shared by callgrind_precision.sh and
# callgrind_skin.sh, which configure the same build folder.
#   benchmarks/callgrind_build.sh TARGET
set -euo pipefail
cd "$(dirname "$0")/.."
[ $# -eq 1 ] || { echo "usage: benchmarks/callgrind_build.sh TARGET" >&2; exit 2; }
bash scripts/setup.sh
command -v valgrind >/dev/null || { echo "callgrind_build: valgrind is missing (apt install valgrind)" >&2; exit 1; }
cmake -S . -B build-callgrind -DCMAKE_BUILD_TYPE=Release -DSINEW_BUILD_TESTS=OFF -DSINEW_BUILD_EXAMPLES=OFF \
  -DSINEW_CHECK_HEADERS=OFF -DSINEW_BUILD_BENCHMARKS=ON -DSINEW_BENCH_ARCH=x86-64-v3 >/dev/null
cmake --build build-callgrind -j "$(nproc)" --target "$1"
