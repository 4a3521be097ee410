#!/usr/bin/env python3
"""The knee flexion over time, from examples/knee_flexion's table: the knee angle with the flexors'
activation (top), and each muscle's force (bottom). Debian's python3-matplotlib.

    /usr/bin/python3 scripts/plot_knee.py out/knee/knee_flexion.csv docs/images/knee_flexion_plot.png
"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

src, dst = sys.argv[1], sys.argv[2]
with open(src, newline="") as f:
    rows = list(csv.DictReader(f))
if not rows:
    sys.exit(f"{src}: no rows")
t = [float(r["time_s"]) for r in rows]
col = lambda k: [float(r[k]) for r in rows]
forces = [k for k in rows[0] if k.endswith("_N")]

fig, (top, bottom) = plt.subplots(2, 1, figsize=(7.5, 6), sharex=True, constrained_layout=True)
top.plot(t, col("knee_angle_deg"), color="black", label="knee flexion")
top.set_ylabel("knee flexion [deg]")
act = top.twinx()
act.plot(t, col("activation"), color="tab:red", linestyle="--", label="biceps femoris activation")
act.set_ylabel("activation", color="tab:red")
act.set_ylim(0, 1.05)
lines = top.get_lines() + act.get_lines()
top.legend(lines, [l.get_label() for l in lines], loc="lower right")
top.grid(alpha=0.3)
for k in forces:
    name = k[: -len("_N")].replace("_", " ")
    bottom.plot(t, col(k), label=name, linestyle="-" if name.startswith("biceps") else ":")
bottom.set_ylabel("muscle force [N]")
bottom.set_xlabel("time [s]")
bottom.legend(ncol=2, fontsize="small")
bottom.grid(alpha=0.3)
fig.suptitle("Knee flexion from the leg phantom (examples/knee_flexion, defaults)")
fig.savefig(dst, dpi=110)
print(f"{dst}: {len(rows)} rows of {src}")
