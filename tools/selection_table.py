#!/usr/bin/env python3
"""The model-selection table of the README: every public map with its envelope fitted with
--model auto (its default efficiency weights and monotone shape); for each candidate, its
efficiency RMSE [pp] and its lowest predicted loss on the check grid under the envelope [W],
the chosen one marked with *.

    cargo build --release && python3 tools/selection_table.py
"""

import json
import pathlib
import subprocess
import tempfile

ROOT = pathlib.Path(__file__).resolve().parent.parent
EVLD = ROOT / "target" / "release" / "evld"
PUBLIC = ROOT / "data" / "motors" / "public"


def main():
    with tempfile.TemporaryDirectory() as tmp:
        header = None
        for m in sorted(PUBLIC.glob("*_grid.csv")):
            env = PUBLIC / m.name.replace("_grid.csv", "_envelope.csv")
            out = pathlib.Path(tmp) / m.stem
            subprocess.run([str(EVLD), "calibrate", str(m), "--envelope", str(env), "--model", "auto",
                            "--no-report", "--out", str(out)], capture_output=True, check=True)
            rows = json.loads((out / "fit.json").read_text())["model_selection"]
            names = [f"{r['model']} ({r['regions']})" for r in rows]
            if header is None:
                header = names
                print("| map | " + " | ".join(header) + " |")
                print("|---|" + "---|" * len(header))
            cells = []
            for r in rows:
                if r["efficiency_rmse_pct_points"] is None:
                    cells.append("—")
                    continue
                mark = "**" if r["chosen"] else ""
                cells.append(f"{mark}{r['efficiency_rmse_pct_points']:.2f} pp, ≥ {r['min_loss_w']:.0f} W{mark}")
            print(f"| {m.name.replace('advisor_mc_', '').replace('_grid.csv', '')} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
