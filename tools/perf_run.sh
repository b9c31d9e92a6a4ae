#!/usr/bin/env bash
# Every measurement of docs/performance.md's table, in one run on one machine, into OUT_DIR
# (default target/perf): criterion benches (medians), whole-process timings of the
# million-point map (GNU time, 5 runs), and the machine it ran on.
# Usage: tools/perf_run.sh [OUT_DIR]   (about 15 minutes on a 2-core machine, after a build)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-target/perf}
mkdir -p "$out"
{ date -u; lscpu | grep -E "Model name|^CPU\(s\)"; } > "$out/machine.txt"
medians() { grep -E "^[a-z0-9_/]+|time:" | awk '/^[a-z0-9_\/]+/ {b=$1} /time:/ {for (i = 1; i <= NF; i++) if ($i == "time:") print b, $(i + 3), $(i + 4)}'; }
cargo bench --bench cli -- --warm-up-time 1 --measurement-time 5 2>/dev/null | medians > "$out/cli.txt"
cargo bench -p evld-sim --bench simulate -- --warm-up-time 2 --measurement-time 6 2>/dev/null | medians > "$out/simulate.txt"
cargo bench -p evld-fit --bench fit -- --warm-up-time 1 --measurement-time 4 2>/dev/null | medians > "$out/fit.txt"
cargo bench -p evld-io --bench read_map -- --warm-up-time 1 --measurement-time 6 2>/dev/null | medians > "$out/read_map.txt"
cargo bench -p evld --bench sweep 2>/dev/null | medians > "$out/sweep.txt"
cargo run --release --example large_map -- target/map_1m.csv > /dev/null
for run in 1 2 3 4 5; do
  /usr/bin/time -f "%e s elapsed, %M KB peak resident" target/release/evld calibrate target/map_1m.csv \
    --no-report --out target/bench-large 2>&1 >/dev/null | tail -1
done > "$out/large_map.txt"
for f in "$out"/*.txt; do echo "== $f"; cat "$f"; done
