#!/usr/bin/env python3
"""The knee tracking a path (knee_flexion --track): for each CSV given, the target and the
reached knee angle above, each muscle's activation below. Debian's python3-matplotlib.

    build/examples/knee_flexion --track "0:0,1.5:120,3:10" --report 0.01 --out out/track120
    build/examples/knee_flexion --track "0:0,1.5:100,3:10" --report 0.01 --out out/track100
    /usr/bin/python3 benchmarks/plot_tracking.py out/track120/knee_flexion.csv \\
        out/track100/knee_flexion.csv docs/images/knee_tracking.png
"""
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

sources, dst = sys.argv[1:-1], sys.argv[-1]
if not sources:
    sys.exit("plot_tracking.py: give one or more knee_flexion.csv files and the PNG to write")
fig, axes = plt.subplots(2, len(sources), figsize=(6 * len(sources), 6.5), sharex=True, squeeze=False)
for col, src in enumerate(sources):
    rows = list(csv.DictReader(open(src)))
    if not rows or "target_angle_deg" not in rows[0]:
        sys.exit(f"plot_tracking.py: {src} has no target_angle_deg column: run knee_flexion with --track")
    t = [float(r["time_s"]) for r in rows]
    target = [float(r["target_angle_deg"]) for r in rows]
    knee = [float(r["knee_angle_deg"]) for r in rows]
    rms = math.sqrt(sum((a - b) ** 2 for a, b in zip(knee, target)) / len(rows))
    top, bottom = axes[0][col], axes[1][col]
    top.plot(t, target, "k--", label="target")
    top.plot(t, knee, "C3", label="knee")
    top.set_ylabel("knee flexion [deg]")
    run = os.path.basename(os.path.dirname(os.path.abspath(src)))
    top.set_title(f"{run}: RMS error {rms:.2f} deg at the rows")
    top.legend(loc="upper right")
    top.grid(alpha=0.3)
    muscles = [k[: -len("_activation")] for k in rows[0] if k.endswith("_activation")]
    for i, m in enumerate(muscles):
        bottom.plot(t, [float(r[m + "_activation"]) for r in rows], f"C{i}", label=m)
    bottom.set_ylabel("activation")
    bottom.set_xlabel("time [s]")
    bottom.set_ylim(-0.02, 1.05)
    bottom.legend(loc="upper right", fontsize=7)
    bottom.grid(alpha=0.3)
fig.tight_layout()
fig.savefig(dst, dpi=110)
print(f"wrote {dst}")
