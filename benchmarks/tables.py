#!/usr/bin/env python3
"""Prints the medians of Google Benchmark JSON files as Markdown tables (for docs/benchmarks.md).
Where a binary ran the STREAM-like triad (BM_StreamTriad), a column "of triad" gives each
kernel's GBps as a fraction of the triad on the same thread count (the last argument of a
benchmark with two or more, else 1 thread).

A fuzz summary (docs/data/fuzz.json, from tests/fuzz/long_run.sh) prints as a table of its
harnesses: executions, rate, coverage and findings.

Usage: benchmarks/tables.py docs/data/bench_spring.json [...]
"""
import json
import sys

# nanoseconds per unit of Google Benchmark's time_unit
NS_PER_UNIT = {"ns": 1.0, "us": 1e3, "ms": 1e6, "s": 1e9}
# counters printed as they are, and those that Google Benchmark writes in seconds (inverted rates)
# and that are printed in ns
COUNTERS = ("ns_per_elem", "GBps", "x_realtime", "work_us", "parallel")
SECONDS_AS_NS = ("ns_per_node",)


def fuzz_table(path, data):
    ctx = data["context"]
    print(f"\n`{path}` ({ctx['num_cpus']} CPUs, {ctx['cpu']}, {ctx['date']}, commit {ctx['commit']}, "
          f"{ctx['compiler']} -fsanitize={ctx['sanitizers']})\n")
    print("| harness | executions | exec/s | seconds | edges covered | corpus | peak RSS [MB] | findings |")
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for r in data["harnesses"]:
        print(f"| {r['harness']} | {r['executions']:,} | {r['exec_per_s']:,} | {r['seconds']} | {r['edges_covered']} | "
              f"{r['corpus_units']} | {r['peak_rss_mb']} | {r['findings']} |")


def main(paths):
    for path in paths:
        with open(path) as f:
            data = json.load(f)
        if "harnesses" in data:
            fuzz_table(path, data)
            continue
        ctx = data["context"]
        print(f"\n`{path}` ({ctx.get('num_cpus')} CPUs at {ctx.get('mhz_per_cpu')} MHz, {ctx.get('date')})\n")
        rows = [b for b in data["benchmarks"] if b.get("aggregate_name") == "median"]
        counters = sorted({k for b in rows for k in b if k in COUNTERS + SECONDS_AS_NS})

        def args(b):
            return b["run_name"].replace("/real_time", "").split("/")[1:]

        def threads(b):
            a = args(b)
            return a[-1] if len(a) >= 2 else "1"

        triad = {threads(b): b["GBps"] for b in rows if b["run_name"].startswith("sinew::bench::BM_StreamTriad")}
        if triad:
            print("STREAM-like triad in this binary: " +
                  ", ".join(f"{v:.1f} GB/s on {t} thread{'s' if t != '1' else ''}" for t, v in sorted(triad.items())) + "\n")
        extra = ["of triad"] if triad and "GBps" in counters else []
        print("| benchmark | median time [ns] | " + " | ".join(counters + extra) + " |")
        print("| --- | ---: | " + " | ".join("---:" for _ in counters + extra) + " |")
        for b in rows:
            name = b["run_name"].replace("/real_time", "")
            vals = []
            for c in counters:
                v = b.get(c)
                if v is not None and c in SECONDS_AS_NS:
                    v *= 1e9
                vals.append("" if v is None else f"{v:.3g}")
            if extra:
                t = triad.get(threads(b))
                vals.append(f"{b['GBps'] / t:.2f}" if t and b.get("GBps") else "")
            ns = b["real_time"] * NS_PER_UNIT[b.get("time_unit", "ns")]
            print(f"| {name} | {ns:.0f} | " + " | ".join(vals) + " |")


if __name__ == "__main__":
    main(sys.argv[1:])
