#!/usr/bin/env python3
"""An independent shape-constrained, efficiency-weighted one-region cubic, for checking evld.

    python tools/independent_cubic.py FIT_DIR

FIT_DIR is the output folder of `evld calibrate MAP --envelope ENV --model poly3 --regions 1
--weights efficiency`: its loss_map.csv gives the points (speed, torque, efficiency, SEM loss),
its fit.json the envelope and poly3's normalisation. This script builds the same problem from
them by itself — the ten terms (T/T_s)^a (w/w_s)^b (a + b <= 3, signed torque), the weights
(d eta / d P_loss)^2 = (P/(P+L)^2)^2 motoring, 1/P^2 generating, and every requirement of the
shape on evld's check grid (161 speeds x 81 torques per quadrant under the envelope, both
quadrants, the envelope's torque at each speed included): loss >= 1e-4 of the map's largest
loss, non-decreasing from each node to the next in |T| and in w — and solves it with
clarabel's Python package in one QP (all requirements at once, no cutting planes).

Prints JSON: objective (sum of w r^2), the same objective and the lowest constraint slack [W] of
evld's coefficients (fit.json) in this problem, efficiency RMSE [pp], lowest loss on the grid
[W], coefficients. Needs numpy and clarabel (pip install numpy clarabel)."""

import csv
import json
import math
import pathlib
import sys

import clarabel
import numpy as np
from scipy import sparse

SPEEDS, TORQUES = 161, 81
MARGIN = 1e-4


def envelope_torque(speeds, torques, w):
    """Linear between the envelope's points, its end values held beyond them."""
    return float(np.interp(w, speeds, torques))


def main(fit_dir):
    fit_dir = pathlib.Path(fit_dir)
    fit = json.loads((fit_dir / "fit.json").read_text())
    model = fit["model"]
    ts = model["terms"][0]["torque_scale_nm"]
    ws = model["terms"][0]["speed_scale_radps"]
    env_w = np.array(model["envelope"]["speed_radps"])
    env_t = np.array(model["envelope"]["max_torque_nm"])
    exponents = [(a, total - a) for total in range(4) for a in range(total, -1, -1)]

    def row(t, w):
        return np.array([(t / ts) ** a * (w / ws) ** b for a, b in exponents])

    points = []
    with open(fit_dir / "loss_map.csv", newline="") as f:
        for r in csv.DictReader(f):
            w = float(r["speed_rpm"]) * math.pi / 30.0
            points.append((float(r["torque_nm"]), w, float(r["efficiency_pct"]) / 100.0, float(r["sem_loss_w"])))
    phi = np.array([row(t, w) for t, w, _, _ in points])
    y = np.array([p[3] for p in points])
    power = np.array([t * w for t, w, _, _ in points])
    sens = np.where(power >= 0.0, power / (power + y) ** 2, 1.0 / np.abs(power))
    weight = sens ** 2
    margin = MARGIN * np.max(np.abs(y))

    # The check grid: nodes by speed and quadrant, rising |T|, the envelope's torque last.
    top, peak = float(np.max(env_w)), float(np.max(env_t))
    columns = []
    for i in range(SPEEDS):
        w = top * i / (SPEEDS - 1)
        limit = envelope_torque(env_w, env_t, w)
        quadrants = []
        for sign in (1.0, -1.0):
            ts_ = [peak * j / (TORQUES - 1) for j in range(TORQUES)]
            col = [sign * t for t in ts_ if t <= limit * (1.0 - 1e-12)] + [sign * limit]
            quadrants.append((w, col))
        columns.append(quadrants)
    g_rows, h = [], []
    for i, quadrants in enumerate(columns):
        for q, (w, col) in enumerate(quadrants):
            rows = [row(t, w) for t in col]
            for r in rows:
                g_rows.append(r)
                h.append(margin)
            for k in range(1, len(rows)):
                g_rows.append(rows[k] - rows[k - 1])
                h.append(0.0)
            if i > 0:
                w0, col0 = columns[i - 1][q]
                for k in range(min(len(col), len(col0)) - 1):
                    if abs(col[k] - col0[k]) <= 1e-12 * peak:
                        g_rows.append(row(col[k], w) - row(col0[k], w0))
                        h.append(0.0)
    g = np.array(g_rows)
    # Scale the unknowns: column norms of the weighted design.
    sw = np.sqrt(weight)
    a = phi * sw[:, None]
    norms = np.linalg.norm(a, axis=0)
    a_s = a / norms
    b = y * sw
    scale_b = np.linalg.norm(b)
    p = sparse.csc_matrix(np.triu(a_s.T @ a_s))
    qv = -(a_s.T @ b) / scale_b
    g_s = g / norms
    gn = np.linalg.norm(g_s, axis=1)
    keep = gn > 0
    g_s, hh = g_s[keep] / gn[keep, None], np.array(h)[keep] / gn[keep] / scale_b
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = 1e-10
    solver = clarabel.DefaultSolver(p, qv, sparse.csc_matrix(-g_s), -hh, [clarabel.NonnegativeConeT(g_s.shape[0])], settings)
    solution = solver.solve()
    if str(solution.status) != "Solved":
        raise SystemExit(f"clarabel: {solution.status}")
    c = np.array(solution.x) * scale_b / norms
    fitted = phi @ c
    residual = y - fitted
    eta_fit = np.where(power >= 0.0, power / (power + fitted), (np.abs(power) - fitted) / np.abs(power))
    eta = np.array([p[2] for p in points])
    grid_losses = [row(t, w) @ c for quadrants in columns for (w, col) in quadrants for t in col]
    # evld's own solution in this problem: its objective and its lowest slack.
    names = [t["name"] for t in model["terms"]]
    ours = np.array([model["regions"][0]["coefficients"][n] for n in names])
    print(json.dumps({
        "objective": float(np.sum(weight * residual ** 2)),
        "objective_of_evld": float(np.sum(weight * (y - phi @ ours) ** 2)),
        "min_slack_of_evld_w": float(np.min(g @ ours - np.array(h))),
        "efficiency_rmse_pct_points": float(100.0 * np.sqrt(np.mean((eta_fit - eta) ** 2))),
        "min_loss_w": float(min(grid_losses)),
        "constraints": int(g_s.shape[0]),
        "coefficients": c.tolist(),
    }))


if __name__ == "__main__":
    main(sys.argv[1])
