#!/usr/bin/env python3
"""The skin's fitted cost model against its cost, from bench_scene's BM_SkinWork (for
docs/performance.md): per configuration (precision, kernels, rotation steps, points) the median ns a
point and step on one thread and on two with every pass parallel, the model (fitted_skin_work_ns,
per point), and which of the two the scene picks on two threads: by the model against a 50 us
threshold, and by the scene's own rule (OpenMP::scene_serial_below_points). A pick that is slower
than the other way says by how much.

Usage: benchmarks/skin_work.py docs/data/bench_skin_work.json
"""
import json
import re
import sys

# a threshold on the fitted model: a scene estimated at or above it runs every pass in parallel
THRESHOLD_NS = 50000.0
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
          "| model [ns] | pick, by the model | pick, by the points |")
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

        by_model = one["estimate_ns"] * points >= THRESHOLD_NS
        print(f"| {precision} | {kernels} | {steps} | {points} | {serial:.2f} | {parallel:.2f} "
              f"| {one['estimate_ns']:.2f} | {pick(by_model)} | {pick(bool(one['parallel']))} |")


def order(item):
    (precision, kernels, steps, points, threads), _ = item
    return (precision != "float", kernels != "grid", steps, points, threads)


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])
