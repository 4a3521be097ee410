#!/usr/bin/env python3
"""Work-precision diagrams from bench_precision's JSON: for each problem, the error at the fixed
time against the wall time per simulated second (median of the repetitions), a line per
integrator; and, where benchmarks/callgrind_precision.sh has counted them, the same errors against
the instructions per simulated second (noise-free). Debian's python3-matplotlib.

    /usr/bin/python3 benchmarks/plot_precision.py docs/data/bench_precision.json \\
        [docs/data/bench_precision_callgrind.json] docs/images/work_precision.png
"""
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

src, dst = sys.argv[1], sys.argv[-1]
counts = json.load(open(sys.argv[2])) if len(sys.argv) > 3 else {}
data = json.load(open(src))
scale = {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}
runs = {}
for b in data["benchmarks"]:
    if b.get("error_occurred") or b.get("aggregate_name", "median") != "median":
        continue
    name = b["run_name"] if "run_name" in b else b["name"]
    _, problem, integrator, _ = name.split("/")
    wall = b["real_time"] * scale[b["time_unit"]] / b["T"]
    key = name[len("BM_WorkPrecision/"):]
    ir = counts.get(key)
    runs.setdefault(problem, {}).setdefault(integrator, []).append(
        (b["dt"], wall, b["error_position"], b["error_angle"], b["error_volume"], ir / b["T"] if ir else None))

problems = ["spring", "damped_spring", "pendulum", "chain", "knee", "knee_free"]
titles = {"spring": "undamped spring (exact)", "damped_spring": "damped spring, zeta 0.1 (exact)",
          "pendulum": "pendulum from 2 rad (exact)", "chain": "muscle chain (RK4 reference)",
          "knee": "knee scene, RMS point position (RK4 reference)",
          "knee_free": "knee scene without a collision rule (RK4 ref.)"}
kinds = 2 if counts else 1  # wall time; instructions
cols = 4
style = {"semi-implicit": "o-", "explicit-euler": "s--", "verlet": "^-", "rk4": "D-"}
colour = {"semi-implicit": "tab:green", "explicit-euler": "tab:blue", "verlet": "tab:red", "rk4": "tab:orange"}
panels = [(p, 2, "error [m]" if p in ("chain", "knee", "knee_free") else "error [m or rad]") for p in problems]
panels += [("knee", 3, "knee angle error [rad]"), ("knee", 4, "muscle volume ratio error")]
per_kind = -(-len(panels) // cols)
fig, axes = plt.subplots(per_kind * kinds, cols, figsize=(4.2 * cols, 3.4 * per_kind * kinds), squeeze=False,
                         constrained_layout=True)
for ax in axes.flat:
    ax.set_visible(False)
for n, (p, e, label) in enumerate(panels):
    for row in range(kinds):
        ax = axes[row * per_kind + n // cols][n % cols]
        ax.set_visible(True)
        for integ, pts in sorted(runs.get(p, {}).items()):
            pts = sorted(pts)
            xs = [q[1] if row == 0 else q[5] for q in pts]
            ys = [q[e] for q in pts]
            keep = [(x, y) for x, y in zip(xs, ys) if x and y > 0]
            if keep:
                ax.loglog(*zip(*keep), style.get(integ, "o-"), color=colour.get(integ), label=integ, markersize=4)
        ax.set_xlabel("wall time per simulated second [s]" if row == 0 else "instructions per simulated second")
        ax.set_ylabel(label)
        t = titles[p] if e == 2 else f"knee scene, {label.split(' [')[0]}"
        ax.set_title(t, fontsize="medium")
        ax.grid(alpha=0.3, which="both")
        if n == 0:
            ax.legend(fontsize="small")
ref = {k[len("reference_"):]: v for k, v in data["context"].items() if k.startswith("reference_")}
fig.suptitle("Work-precision (benchmarks/integrate/bench_precision.cpp); references: " +
             "; ".join(f"{k}: {v.split(':')[0]}" for k, v in sorted(ref.items())), fontsize="medium")
fig.savefig(dst, dpi=90)
print(f"{dst}: {sum(len(v) for r in runs.values() for v in r.values())} runs")
