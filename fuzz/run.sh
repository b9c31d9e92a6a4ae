#!/usr/bin/env bash
# Run every fuzz target for a bounded time (default 60 s each): `fuzz/run.sh [SECONDS]`.
# cargo-fuzz needs nightly features; RUSTC_BOOTSTRAP=1 lets the stable toolchain provide them.
set -euo pipefail
cd "$(dirname "$0")"
seconds="${1:-60}"
command -v cargo-fuzz >/dev/null || cargo install cargo-fuzz --locked
for target in csv_map xlsx_map cycle vehicle_toml calibrate_points fit_json; do
    mkdir -p "work/$target"
    RUSTC_BOOTSTRAP=1 cargo fuzz run "$target" "work/$target" "corpus/$target" -- \
        -max_total_time="$seconds" -rss_limit_mb=2048 -max_len=65536 2>&1 | tee "work/$target.log" | grep -E "^(Done|#[0-9]+.*DONE)|ERROR|panicked" || true
done
