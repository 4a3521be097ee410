#!/usr/bin/env python3
"""Prints the medians of Google Benchmark JSON files as Markdown tables (for docs/benchmarks.md).

Usage: benchmarks/tables.py docs/data/bench_spring.json [...]
"""
import json
import sys


def main(paths):
    for path in paths:
        with open(path) as f:
            data = json.load(f)
        ctx = data["context"]
        print(f"\n`{path}` ({ctx.get('num_cpus')} CPUs at {ctx.get('mhz_per_cpu')} MHz, {ctx.get('date')})\n")
        rows = [b for b in data["benchmarks"] if b.get("aggregate_name") == "median"]
        counters = sorted({k for b in rows for k in b if k in ("ns_per_elem", "GBps", "x_realtime")})
        print("| benchmark | median time [ns] | " + " | ".join(counters) + " |")
        print("| --- | ---: | " + " | ".join("---:" for _ in counters) + " |")
        for b in rows:
            name = b["run_name"].replace("/real_time", "")
            vals = []
            for c in counters:
                v = b.get(c)
                vals.append("" if v is None else f"{v:.3g}")
            print(f"| {name} | {b['real_time']:.0f} | " + " | ".join(vals) + " |")


if __name__ == "__main__":
    main(sys.argv[1:])
