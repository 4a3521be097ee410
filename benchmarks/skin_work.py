#!/usr/bin/env python3
"""The skin's work estimate against its cost, from bench_scene's BM_SkinWork (for docs/benchmarks.md,
"The skin's work estimate"): per configuration (precision, kernels, rotation steps, points) the
median ns a point and step on one thread and on two with every pass parallel, the estimate
(ShapeMatchingSkin::work_ns plus the state's updates, per point), and which of the two the scene
picks on two threads, with the old estimate (20 ns a point with the grid kernels, 35 with the general
ones, for every precision and step count) and with the current one. A pick that is slower than the
other way says by how much.

Usage: benchmarks/skin_work.py docs/data/bench_skin_work.json
"""
import json
import re
import sys

# OpenMP::scene_serial_below_ns: a scene estimated at or above it runs every pass in parallel
THRESHOLD_NS = 50000.0
# the old estimate per point, with the state's 0.75 ns (three values at 0.25 ns)
OLD_NS = {"grid": 20.75, "general": 35.75}
NAME = re.compile(r"BM_SkinWork<(\w+)>/(\d+)/(\d)/(\d)/(\d)/real_time")


def main(path):
    with open(path) as f:
        data = json.load(f)
    ctx = data["context"]
    print(f"`{path}` ({ctx.get('num_cpus')} CPUs at {ctx.get('mhz_per_cpu')} MHz, {ctx.get('date')})\n")
    runs = {}
    for b in data["benchmarks"]:
        m = NAME.match(b["name"])
        if b.get("aggregate_name") != "median" or not m:
            continue
        precision, n, grid, steps, threads = m.group(1), int(m.group(2)), m.group(3), int(m.group(4)), int(m.group(5))
        runs[(precision, "grid" if grid == "1" else "general", steps, n ** 3, threads)] = b
    print("| precision | kernels | steps | points | one thread [ns] | two, every pass parallel [ns] "
          "| estimate [ns] | pick, old estimate | pick, now |")
    print("| --- | --- | ---: | ---: | ---: | ---: | ---: | --- | --- |")
    for (precision, kernels, steps, points, threads), one in sorted(runs.items(), key=order):
        if threads != 1:
            continue
        two = runs[(precision, kernels, steps, points, 2)]
        serial, parallel = one["ns_per_elem"], two["ns_per_elem"]

        def pick(is_parallel):
            took = parallel if is_parallel else serial
            slower = f" ({took / min(serial, parallel):.2f}×)" if took > min(serial, parallel) else ""
            return ("parallel" if is_parallel else "serial") + slower

        old = OLD_NS[kernels] * points >= THRESHOLD_NS
        print(f"| {precision} | {kernels} | {steps} | {points} | {serial:.2f} | {parallel:.2f} "
              f"| {one['estimate_ns']:.2f} | {pick(old)} | {pick(bool(one['parallel']))} |")


def order(item):
    (precision, kernels, steps, points, threads), _ = item
    return (precision != "float", kernels != "grid", steps, points, threads)


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])
