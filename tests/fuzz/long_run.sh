#!/usr/bin/env bash
# The long fuzz runs of docs/reliability.md: each harness for RUNS executions from its seeds, then
# docs/data/fuzz.json from their logs (benchmarks/tables.py prints it as a table).
#   tests/fuzz/long_run.sh [RUNS]            default 1000000; builds build-fuzz with Clang if needed
#   tests/fuzz/long_run.sh --summarize DIR   only the JSON, from the logs of an earlier run in DIR
set -euo pipefail
cd "$(dirname "$0")/../.."
harnesses=(manifest pgm nrrd_raw png nrrd_gzip nifti stack)
if [ "${1:-}" = "--summarize" ]; then
  logs="$2"
else
  runs="${1:-1000000}"
  logs="build-fuzz/long_run"
  if [ ! -x build-fuzz/tests/fuzz/fuzz_stack ]; then
    cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_COMPILER=clang++ -DSINEW_FUZZ=ON \
      -DSINEW_BUILD_EXAMPLES=OFF -DSINEW_BUILD_BENCHMARKS=OFF -DSINEW_CHECK_HEADERS=OFF -DSINEW_WITH_CUDA=OFF
    cmake --build build-fuzz -j "$(nproc)"
  fi
  rm -rf "$logs"
  mkdir -p "$logs"
  git rev-parse --short HEAD >"$logs/commit.txt"  # the tree the harnesses were built from
  for h in "${harnesses[@]}"; do
    mkdir -p "$logs/corpus_$h"
    start=$(date +%s)
    set +e
    "build-fuzz/tests/fuzz/fuzz_$h" -runs="$runs" -timeout=10 -rss_limit_mb=2048 -max_len=65536 -print_final_stats=1 \
      -artifact_prefix="$logs/crash_$h-" "$logs/corpus_$h" "tests/fuzz/corpus/$h" >"$logs/$h.log" 2>&1
    echo "$h $? $(($(date +%s) - start))" >>"$logs/summary.txt"
    set -e
  done
fi
/usr/bin/python3 - "$logs" "${harnesses[@]}" <<'PY'
import glob, json, os, platform, re, sys, time
logs, harnesses = sys.argv[1], sys.argv[2:]
ends = {}
for line in open(os.path.join(logs, "summary.txt")):
    h, rc, secs = line.split()
    ends[h] = (int(rc), int(secs))
rows = []
for h in harnesses:
    text = open(os.path.join(logs, h + ".log"), errors="replace").read()
    stat = dict(re.findall(r"stat::(\w+):\s+(\d+)", text))
    done = re.findall(r"DONE\s+cov: (\d+) ft: (\d+) corp: (\d+)/", text)
    crashes = glob.glob(os.path.join(logs, f"crash_{h}-*"))
    rows.append({"harness": h, "executions": int(stat.get("number_of_executed_units", 0)),
                 "exec_per_s": int(stat.get("average_exec_per_sec", 0)), "seconds": ends[h][1],
                 "edges_covered": int(done[-1][0]) if done else None, "corpus_units": int(done[-1][2]) if done else None,
                 "peak_rss_mb": int(stat.get("peak_rss_mb", 0)), "findings": len(crashes), "exit_code": ends[h][0]})
cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), platform.machine())
commit = open(os.path.join(logs, "commit.txt")).read().strip()
out = {"context": {"date": time.strftime("%Y-%m-%d"), "cpu": cpu, "num_cpus": os.cpu_count(), "commit": commit,
                   "sanitizers": "fuzzer,address,undefined", "compiler": "clang++"}, "harnesses": rows}
os.makedirs("docs/data", exist_ok=True)
with open("docs/data/fuzz.json", "w") as f:
    json.dump(out, f, indent=1)
print("docs/data/fuzz.json:", ", ".join(f"{r['harness']} {r['executions']} runs, {r['findings']} findings" for r in rows))
PY
