"""The same job as `evld calibrate MAP --envelope ENV --regions 2 --no-report`, written as an
engineer would in a few lines of numpy + scipy: read the map (numpy.loadtxt), the SEM loss of
every point, the thesis model P_loss = P_base + K_T*T^2 + K_I*w + K_W*w^3 fitted to the
efficiency-weighted least squares with coefficients >= 0 (scipy.optimize.nnls), one fit per
region split at the envelope's base speed, and the loss map written beside it (numpy.savetxt).
It has none of evld's checks, caveats, continuity or shape certificate: a lower bound on the
work. Used by benches/vs_scipy.py (`just bench-vs-scipy`).

Usage: python benches/scipy_fit.py MAP.csv ENVELOPE.csv OUT_DIR [read-fit-only]
(`read-fit-only`: the coefficients alone, no loss map written: the script a user would time.)
"""
import json
import os
import sys

import numpy as np
from scipy.optimize import nnls


def main(map_path, envelope_path, out_dir, only=None):
    speed_rpm, torque_nm, eta_pct = np.loadtxt(map_path, delimiter=",", skiprows=1, unpack=True)
    env_rpm, env_nm = np.loadtxt(envelope_path, delimiter=",", skiprows=1, unpack=True)
    w = speed_rpm * np.pi / 30.0
    eta = eta_pct / 100.0
    p_mech = torque_nm * w
    loss = np.where(p_mech >= 0, p_mech * (1.0 / eta - 1.0), np.abs(p_mech) * (1.0 - eta))
    # Efficiency weights (d eta / d loss)^2, motoring.
    sensitivity = p_mech / (p_mech + loss) ** 2
    env_w = env_rpm * np.pi / 30.0
    base_radps = np.max(env_w * env_nm) / np.max(env_nm)
    design = np.column_stack([np.ones_like(w), torque_nm**2, w, w**3])
    fitted = np.empty_like(loss)
    regions = {}
    for name, mask in (("constant_torque", w <= base_radps), ("constant_power", w > base_radps)):
        scale = np.abs(design[mask]).max(axis=0)
        a = design[mask] / scale * sensitivity[mask, None]
        x, _ = nnls(a, loss[mask] * sensitivity[mask])
        c = x / scale
        fitted[mask] = design[mask] @ c
        regions[name] = dict(zip(["p_base_w", "k_t", "k_i", "k_w"], c.tolist()))
    os.makedirs(out_dir, exist_ok=True)
    with open(os.path.join(out_dir, "fit.json"), "w") as f:
        json.dump({"base_speed_radps": base_radps, "regions": regions}, f, indent=1)
    if only == "read-fit-only":
        return
    fitted_eta = p_mech / (p_mech + fitted)
    table = np.column_stack([speed_rpm, torque_nm, eta_pct, loss, fitted, fitted - loss, 100 * fitted_eta])
    np.savetxt(
        os.path.join(out_dir, "loss_map.csv"),
        table,
        fmt="%.4f",
        delimiter=",",
        header="speed_rpm,torque_nm,efficiency_pct,sem_loss_w,fitted_loss_w,fitted_minus_sem_w,fitted_efficiency_pct",
        comments="",
    )


if __name__ == "__main__":
    main(*sys.argv[1:5])
