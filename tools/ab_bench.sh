#!/usr/bin/env bash
# A/B of criterion bench executables on a noisy machine: runs each executable in turn,
# ROUNDS times (A B C A B C …), and prints each benchmark's median of the per-run medians.
# Usage: tools/ab_bench.sh ROUNDS FILTER NAME=EXECUTABLE...
#   e.g. tools/ab_bench.sh 5 wltc3b head=/tmp/bench-head new=target/release/deps/simulate-…
# (build an executable with `cargo bench -p evld-sim --bench simulate --no-run`; for another
# commit, in a `git worktree` of it, and copy it out before building the next).
set -euo pipefail
rounds=$1; filter=$2; shift 2
out=$(mktemp -d)
for ((r = 1; r <= rounds; r++)); do
  for spec in "$@"; do
    name=${spec%%=*}; exe=${spec#*=}
    "$exe" --bench --warm-up-time 1 --measurement-time 3 --noplot "$filter" 2>/dev/null |
      awk -v n="$name" '/^[a-z0-9_]+/ {b=$1} /time:/ {for (i = 1; i <= NF; i++) if ($i == "time:") print n, b, $(i + 3), $(i + 4)}' >> "$out/all"
  done
done
python3 - "$out/all" <<'PY'
import sys, statistics, collections
scale = {"ns": 1e-3, "µs": 1.0, "us": 1.0, "ms": 1e3}
runs = collections.defaultdict(list)
for line in open(sys.argv[1]):
    name, bench, value, unit = line.split()
    runs[(bench, name)].append(float(value) * scale[unit])
for (bench, name), values in sorted(runs.items()):
    print(f"{bench:36} {name:8} median {statistics.median(values):8.1f} µs  runs {', '.join(f'{v:.1f}' for v in values)}")
PY
