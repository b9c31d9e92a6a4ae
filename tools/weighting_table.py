#!/usr/bin/env python3
"""The weighting table of the README: every public map with its envelope, the thesis model
(one region) and --model auto, fitted with --weights uniform, relative and efficiency; each
fit's loss RMSE [W] and efficiency RMSE [pp] over all its points (from fit.json).

    cargo build --release && python3 tools/weighting_table.py

Prints a Markdown table. Uses only the standard library."""

import json
import math
import pathlib
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parent.parent
EVLD = ROOT / "target" / "release" / "evld"
PUBLIC = ROOT / "data" / "motors" / "public"
WEIGHTS = ["uniform", "relative", "efficiency"]


def fit(map_path, envelope, model, weights, out):
    args = [str(EVLD), "calibrate", str(map_path), "--model", model, "--weights", weights,
            "--no-report", "--out", str(out)]
    if envelope:
        args += ["--envelope", str(envelope)]
    done = subprocess.run(args, capture_output=True, text=True)
    if done.returncode != 0:
        return None
    f = json.loads((out / "fit.json").read_text())
    n = sum(r["points"] for r in f["regions"])
    loss = math.sqrt(sum(r["rmse_w"] ** 2 * r["points"] for r in f["regions"]) / n)
    eta = math.sqrt(sum(r["efficiency_rmse_pct_points"] ** 2 * r["points"] for r in f["regions"]) / n)
    chosen = f["settings"]["chosen_model"] + f" ({len(f['regions'])})"
    return loss, eta, chosen


def main():
    maps = sorted(p for p in PUBLIC.glob("*_grid.csv"))
    print("| map | model | " + " | ".join(f"{w}: loss RMSE [W] / η RMSE [pp]" for w in WEIGHTS) + " |")
    print("|---|---|" + "---|" * len(WEIGHTS))
    with tempfile.TemporaryDirectory() as tmp:
        for k, m in enumerate(maps):
            envelope = PUBLIC / m.name.replace("_grid.csv", "_envelope.csv")
            for model in ["thesis", "auto"]:
                cells = []
                for w in WEIGHTS:
                    r = fit(m, envelope if envelope.exists() else None, model, w, pathlib.Path(tmp) / f"{k}-{model}-{w}")
                    if r is None:
                        cells.append("refused")
                    else:
                        label = f" {r[2]}" if model == "auto" else ""
                        cells.append(f"{r[0]:.0f} / {r[1]:.2f}{label}")
                print(f"| {m.name.replace('advisor_mc_', '').replace('_grid.csv', '')} | {model} | " + " | ".join(cells) + " |")
                sys.stdout.flush()


if __name__ == "__main__":
    main()
