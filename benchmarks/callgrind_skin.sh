#!/usr/bin/env bash
# Instructions per node per step of bench_bullet's sinew scene (benchmarks/peer/lattice.hpp) under
# callgrind, counting only the steps (--toggle-collect=run_steps): the noise-free figure beside
# bench_bullet's times. callgrind faults on AVX-512, so skin_steps is built for x86-64-v3 in
# build-callgrind/ (256-bit vectors, as GCC's -march=native also prefers on this machine).
#   benchmarks/callgrind_skin.sh [STEPS]     (default 50)
set -euo pipefail
cd "$(dirname "$0")/.."
steps=${1:-50}
bash benchmarks/callgrind_build.sh skin_steps
bin=build-callgrind/benchmarks/skin_steps
tmp=$(mktemp -d)
printf '%-8s %-8s %6s %14s\n' scalar kernels nodes "Ir/node/step"
for scalar in float double; do
  for kernels in grid general; do
    for n in 10 20 30; do
      valgrind --tool=callgrind --toggle-collect='*run_steps*' --callgrind-out-file="$tmp/cg" "$bin" "$n" "$steps" \
        "$scalar" "$kernels" >/dev/null 2>"$tmp/log" || { cat "$tmp/log" >&2; exit 1; }
      ir=$(sed -n 's/^summary: \([0-9]*\).*/\1/p' "$tmp/cg")
      [ -n "$ir" ] || { echo "callgrind_skin: no count for $scalar $kernels $n" >&2; exit 1; }
      awk -v s="$scalar" -v k="$kernels" -v n="$n" -v ir="$ir" -v steps="$steps" \
        'BEGIN { printf "%-8s %-8s %6d %14.1f\n", s, k, n * n * n, ir / (steps * n * n * n) }'
    done
  done
done
rm -rf "$tmp"
