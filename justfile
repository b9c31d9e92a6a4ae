# Convenience recipes; each is one plain cargo command (see the README).

# Calibrate a motor map (default: the bundled stand-in).
calibrate map="data/motors/s3m3_standin.xlsx" *args="":
    cargo run --release -- calibrate {{map}} {{args}}

# Simulate EV Model 1 or 2 on a cycle (default: WLTC class 3b).
simulate *args="":
    cargo run --release -- simulate {{args}}

# Regenerate the bundled stand-in motor files (byte-for-byte reproducible).
standin:
    cargo run --release -- standin

# Everything CI runs.
ci:
    .ci/run

# Benchmarks (medians printed by criterion).
bench:
    cargo bench --workspace

# Regenerate the README's figures (docs/*.png) from the bundled stand-in and the public pm25 map; copied from the report runs of tests/outputs.rs; then the pm25 report's verdict box (headless Chromium).
docs-figure:
    EVLD_RECORD_DOCS=1 cargo test --test outputs
    tools/docs_verdict.sh

# Fuzz every target for SECONDS each (needs cargo-fuzz; uses RUSTC_BOOTSTRAP=1 on stable).
fuzz seconds="60":
    fuzz/run.sh {{seconds}}

# Licences, bans and sources of every dependency (cargo-deny; advisories need GitHub access).
audit:
    cargo deny check licenses bans sources

# Whole process on a 1 000 000-point CSV map: time and peak memory (GNU time).
bench-large:
    cargo run --release --example large_map -- target/map_1m.csv
    /usr/bin/time -f "%e s elapsed, %M KB peak resident" target/release/evld calibrate target/map_1m.csv --no-report --out target/bench-large

# The same with 17 significant digits a number (about 55 MB, as numpy's savetxt writes) and two regions.
bench-large-full:
    cargo run --release --example large_map -- target/map_1m_full.csv 1000 1000 full
    /usr/bin/time -f "%e s elapsed, %M KB peak resident" target/release/evld calibrate target/map_1m_full.csv --regions 2 --no-report --out target/bench-large-full

# evld against a numpy + scipy script (benches/scipy_fit.py) on two 1 000 000-point maps with
# 17-digit numbers and their envelope, two regions: a 1000 × 1000 grid and a scattered dyno
# log (every point its own speed), interleaved 3 times: medians and the ratios.
bench-vs-scipy:
    cargo build --release
    cargo run --release --example large_map -- target/map_1m_full.csv 1000 1000 full
    cargo run --release --example large_map -- target/map_1m_scattered.csv 1000 1000 scattered
    test -x target/bench-venv/bin/python || (python3 -m venv target/bench-venv && target/bench-venv/bin/pip install --quiet numpy scipy)
    python3 benches/vs_scipy.py target/release/evld target/bench-venv/bin/python 3 grid=target/map_1m_full.csv:target/map_1m_full_envelope.csv scattered=target/map_1m_scattered.csv:target/map_1m_scattered_envelope.csv

# A million-point map's calibration with its report (every figure, PNG and SVG), whole
# process, time and peak memory: the grid and the scattered log, three runs each.
bench-large-report:
    cargo build --release
    cargo run --release --example large_map -- target/map_1m_full.csv 1000 1000 full
    cargo run --release --example large_map -- target/map_1m_scattered.csv 1000 1000 scattered
    for k in 1 2 3; do for map in full scattered; do /usr/bin/time -f "$map: %e s elapsed, %M KB peak resident" target/release/evld calibrate target/map_1m_$map.csv --envelope target/map_1m_${map}_envelope.csv --regions 2 --out target/bench-report-$map > /dev/null; du -sh target/bench-report-$map; done; done

# A long logged drive (US06 × 50 at 10 Hz: 299 951 steps) simulated with its report, whole
# process, time and peak memory, three runs.
bench-long-run:
    cargo build --release
    python3 benches/long_cycle.py data/cycles/us06.csv 50 10 target/us06_x50_10hz.csv
    for k in 1 2 3; do /usr/bin/time -f "%e s elapsed, %M KB peak resident" target/release/evld simulate --cycle target/us06_x50_10hz.csv --out target/bench-long-run > /dev/null; du -sh target/bench-long-run; done

# The million-point map as an xlsx workbook (19.5 MB): whole process, time and peak memory.
bench-large-xlsx:
    cargo build --release
    test -x target/bench-venv/bin/python || python3 -m venv target/bench-venv
    target/bench-venv/bin/pip install --quiet XlsxWriter
    target/bench-venv/bin/python benches/large_xlsx.py target/map_1m.xlsx
    /usr/bin/time -f "%e s elapsed, %M KB peak resident" target/release/evld calibrate target/map_1m.xlsx --no-report --out target/bench-large-xlsx
