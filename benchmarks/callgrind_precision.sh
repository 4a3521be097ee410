#!/usr/bin/env bash
# Instruction counts of the work-precision runs (bench_precision --run NAME) under callgrind,
# counting only the run itself (--toggle-collect=run_config): a noise-free second axis for the
# work-precision plot. callgrind faults on AVX-512, so the binary is built for x86-64-v3 in
# build-callgrind/. Writes docs/data/bench_precision_callgrind.json ({name: instructions}).
# The knee runs (with and without the rule) below dt = 2e-4 s are left out (each would take minutes under callgrind).
#   benchmarks/callgrind_precision.sh
set -euo pipefail
cd "$(dirname "$0")/.."
bash benchmarks/callgrind_build.sh bench_precision
bin=build-callgrind/benchmarks/bench_precision
tmp=$(mktemp -d)
out=docs/data/bench_precision_callgrind.json
echo "{" > "$out.partial"
first=1
while read -r name; do
  case "$name" in knee*/*/dt:0.000100 | knee*/*/dt:0.000050) continue ;; esac
  valgrind --tool=callgrind --toggle-collect='*run_config*' --callgrind-out-file="$tmp/cg" "$bin" --run "$name" \
    >/dev/null 2>"$tmp/log"
  ir=$(sed -n 's/^summary: \([0-9]*\).*/\1/p' "$tmp/cg")
  [ -n "$ir" ] || { echo "callgrind_precision: no count for $name" >&2; cat "$tmp/log" >&2; exit 1; }
  [ $first -eq 1 ] || echo "," >> "$out.partial"
  first=0
  printf '  "%s": %s' "$name" "$ir" >> "$out.partial"
  echo "$name: $ir instructions"
done < <("$bin" --list)
printf '\n}\n' >> "$out.partial"
mv "$out.partial" "$out"
rm -rf "$tmp"
echo "callgrind_precision: wrote $out"
