#!/usr/bin/env bash
# The skin-quality sweep of docs/benchmarks.md: the knee flexion (3 s, the example's defaults)
# with several fat lattices and collision rules; prints one Markdown row per run with the peak
# flexion, the most inverted elements at a report, the worst element volume ratio and the wall
# time. Usage: scripts/skin_sweep.sh [build-dir]   (default build-test, built by scripts/dev.sh test)
set -euo pipefail
cd "$(dirname "$0")/.."
exe="${1:-build-test}/examples/knee_flexion"
[[ -x "$exe" ]] || { echo "skin_sweep: $exe not found; build it first (scripts/dev.sh test)" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "| rays | ring spacing [m] | layers | knee k [N/m] | rule | points | peak [deg] | most inverted | worst volume ratio | wall [s] |"
echo "| ---: | ---: | ---: | ---: | --- | ---: | ---: | ---: | ---: | ---: |"
run() {
  local rays=$1 spacing=$2 layers=$3 rule=$4 knee=${5:-600} out start end
  start=$(date +%s.%N)
  out=$("$exe" --rays "$rays" --ring-spacing "$spacing" --layers "$layers" --collision "$rule" \
    --knee-stiffness "$knee" --out "$tmp")
  end=$(date +%s.%N)
  local points peak inverted ratio
  points=$(sed -n 's/^fat lattice: \([0-9]*\) points.*/\1/p' <<<"$out")
  peak=$(sed -n 's/^peak knee flexion \([0-9.]*\) deg.*/\1/p' <<<"$out")
  ratio=$(sed -n 's/.*worst fat element volume ratio \([-0-9.]*\);.*/\1/p' <<<"$out")
  inverted=$(sed -n 's/.*most inverted elements at a report \([0-9]*\);.*/\1/p' <<<"$out")
  printf "| %s | %s | %s | %s | %s | %s | %s | %s | %s | %.1f |\n" "$rays" "$spacing" "$layers" "$knee" "$rule" "$points" "$peak" \
    "$inverted" "$ratio" "$(awk "BEGIN { print $end - $start }")"
}
run 16 0.02 2 projection   # the lattice of the first version
run 16 0.02 1 projection
run 24 0.02 1 projection
run 16 0.01 1 projection
run 24 0.01 1 projection   # the default
run 32 0.01 1 projection
run 24 0.01 2 projection
run 24 0.01 1 none         # no collision rule: the fat passes through the muscles
run 24 0.01 1 full
run 24 0.01 1 projection 2000  # stiffer knee elements
