#!/usr/bin/env bash
# Every report the reports issue checks, rendered by ../shared/tools/report-shots.sh:
# the stand-in, each public map with --model auto --regions 2, the default simulation and a
# simulation with the UQM PM100 (the thesis car geared for it). Usage: tools/report_shots_all.sh OUT
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:?usage: tools/report_shots_all.sh OUT}
mkdir -p "$out"
cargo build --release --quiet
evld=target/release/evld
public=data/motors/public
$evld calibrate --out "$out/standin" >/dev/null 2>&1
for m in ac25 ac59 pm100_uqm pm25 pm32 prius_jpn; do
  $evld calibrate $public/advisor_mc_${m}_grid.csv --envelope $public/advisor_mc_${m}_envelope.csv \
    --model auto --regions 2 --out "$out/$m" >/dev/null 2>&1
done
$evld simulate --out "$out/sim" >/dev/null 2>&1
sed 's/gear_ratio = 8.67/gear_ratio = 3.38/' data/vehicles/thesis_city_car.toml > "$out/car_pm100.toml"
$evld simulate --motor $public/advisor_mc_pm100_uqm_grid.csv --envelope $public/advisor_mc_pm100_uqm_envelope.csv \
  --vehicle "$out/car_pm100.toml" --losses "$out/pm100_uqm/fit.json" --out "$out/sim_pm100" >/dev/null 2>&1
for r in standin ac25 ac59 pm100_uqm pm25 pm32 prius_jpn sim sim_pm100; do
  echo "== $r"
  ../shared/tools/report-shots.sh "$out/$r" "$out/shots/$r" | tail -4
done
