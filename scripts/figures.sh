#!/usr/bin/env bash
# Regenerates the pictures of the README and docs/ from a run of the knee example at its
# defaults: the viewer at rest and at peak flexion (headless Chromium, examples/viewer/tools/
# e2e.mjs), and the knee angle and muscle forces over time (scripts/plot_knee.py, matplotlib).
#   scripts/figures.sh      writes docs/images/knee_rest.png, knee_flexed.png, knee_flexion_plot.png
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh --test
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j "$(nproc 2>/dev/null || echo 2)" --target knee_flexion
./build/examples/knee_flexion --out out/knee --report 0.02 >/dev/null
# the time of peak flexion, from the table
peak=$(/usr/bin/python3 -c "
import csv; r = list(csv.DictReader(open('out/knee/knee_flexion.csv')))
print(max(r, key=lambda x: float(x['knee_angle_deg']))['time_s'])")
shots=$(mktemp -d)
node examples/viewer/tools/e2e.mjs --glb out/knee/knee_flexion.glb --shots "$shots" --at "0,$peak"
mkdir -p docs/images
cp "$shots/viewer_t0.00.png" docs/images/knee_rest.png
cp "$shots/viewer_t$(printf '%.2f' "$peak").png" docs/images/knee_flexed.png
rm -rf "$shots"
/usr/bin/python3 scripts/plot_knee.py out/knee/knee_flexion.csv docs/images/knee_flexion_plot.png
echo "figures: docs/images/knee_rest.png, knee_flexed.png (t = $peak s), knee_flexion_plot.png"
