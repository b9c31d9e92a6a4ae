#!/usr/bin/env bash
# The README's verdict figure (docs/pm25_verdict.png): the calibrate report of ADVISOR's pm25
# map with --model auto --regions 2, its verdict box rendered in headless Chromium.
# Needs chromium and playwright: ../shared/tools/report-shots.sh installs both on first use.
set -euo pipefail
cd "$(dirname "$0")/.."
out=target/docs-verdict
cargo run --release --quiet -- calibrate data/motors/public/advisor_mc_pm25_grid.csv \
  --envelope data/motors/public/advisor_mc_pm25_envelope.csv --model auto --regions 2 --out "$out" >/dev/null
venv="${XDG_CACHE_HOME:-$HOME/.cache}/report-shots-venv"
if [ ! -x "$venv/bin/python" ]; then
  ../shared/tools/report-shots.sh "$out" target/docs-verdict-shots >/dev/null
fi
"$venv/bin/python" tools/verdict_shot.py "$(pwd)/$out/index.html" docs/pm25_verdict.png
echo "wrote docs/pm25_verdict.png"
