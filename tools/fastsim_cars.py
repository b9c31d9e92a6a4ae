#!/usr/bin/env python3
"""FASTSim 3's own cars, run by FASTSim and written out for evld.

    python tools/fastsim_cars.py OUT_DIR CYCLE_CSV...

For each of FASTSim 3.1's resource cars "2022 Tesla Model 3 RWD thrml.yaml" and
"2020 Chevrolet Bolt EV thrml.yaml": the car as FASTSim holds it, with its thermal models
(cabin, HVAC, battery temperature) off and its battery's efficiency 1 (evld's pack is given
no resistance, so both report the energy at the battery's terminals: the motor's electrical
energy plus the auxiliary load), run on each cycle (CSV with time_s and speed_kmh or
speed_mps, as evld reads them). Writes to OUT_DIR, per car KEY (tesla_model_3, bolt_ev):

- KEY.toml: the evld vehicle: FASTSim's mass, wheels (count, radius, inertia), transmission
  efficiency, road load C0 = wheel_rr_coef·m·g, C2 = ½·ρ·C_d·A (the air density FASTSim's drag uses, fastsim.Air's at 22 °C and 180 m, checked against the drag FASTSim books; g = 9.80665),
  auxiliary load, and one [[motors]] machine: the η(P) curve at FASTSim's pwr_out_max, by
  FASTSim's interpolation (Linear, or Step: Lower), with an envelope that gives the curve's
  power from a low base speed (FASTSim's machine has a power limit alone);
- KEY_curve.csv: the curve (power_fraction, efficiency) exactly as FASTSim holds it;

and prints JSON: {KEY: {CYCLE_STEM: {"battery_wh_per_km", "distance_km"}}}. Needs fastsim 3.1
(pip install fastsim).
"""

import csv
import json
import os
import sys

import fastsim as fsim
import numpy as np

CARS = {
    "tesla_model_3": "2022 Tesla Model 3 RWD thrml.yaml",
    "bolt_ev": "2020 Chevrolet Bolt EV thrml.yaml",
}

# FASTSim 3's gravity (uc::ACC_GRAV).
GRAVITY = 9.80665


def read_cycle(path):
    with open(path, newline="") as f:
        rows = [r for r in csv.reader(f) if r and not r[0].startswith("#")]
    header = [h.strip().lower() for h in rows[0]]
    time_s, speed_mps = [], []
    for r in rows[1:]:
        row = dict(zip(header, r))
        time_s.append(float(row["time_s"]))
        speed_mps.append(float(row["speed_kmh"]) / 3.6 if "speed_kmh" in row else float(row["speed_mps"]))
    return time_s, speed_mps


def prepared(resource):
    veh = fsim.Vehicle.from_resource(resource).to_dict()
    veh["cabin"] = "None"
    veh["hvac"] = "None"
    bev = veh["pt_type"]["BEV"]
    bev["res"]["thrml"] = "None"
    bev["res"]["eff_interp"] = {"Constant": 1.0}
    return veh


def curve_of(veh):
    em = veh["pt_type"]["BEV"]["em"]
    interp = em["eff_interp_achieved"]
    grid = interp["data"]["grid"][0]
    grid = grid["data"] if isinstance(grid, dict) else grid
    values = interp["data"]["values"]
    values = values["data"] if isinstance(values, dict) else values
    strategy = interp["strategy"]
    step_lower = isinstance(strategy, dict) and strategy.get("Step") == "Lower"
    return list(grid), list(values), step_lower, em["pwr_out_max_watts"]


def run(veh, time_s, speed_mps):
    vehicle = fsim.Vehicle.from_dict(veh)
    cycle = fsim.Cycle.from_dict({"time_seconds": time_s, "speed_meters_per_second": speed_mps})
    sd = fsim.SimDrive(vehicle, cycle)
    sd.run()
    out = sd.to_dict()
    res = out["veh"]["pt_type"]["BEV"]["res"]["history"]
    dt = np.diff(np.array(time_s), prepend=time_s[0])
    battery_j = float(np.sum(np.array(res["pwr_out_electrical_watts"]) * dt))
    dist_km = out["veh"]["state"]["dist_meters"] / 1000.0
    # The air density FASTSim's drag uses: fastsim.Air at its defaults (22 °C, 180 m), whatever
    # the history's air-density (1.2) and elevation columns say; checked against the drag power
    # FASTSim booked, Σ P_drag·Δt / Σ ½·C_d·A·v̄³·Δt.
    air_density = fsim.Air.get_density(None, None)
    hist = out["veh"]["history"]
    ch = veh["chassis"]
    v_ach = np.array(hist["speed_ach_meters_per_second"])
    v_mean = np.concatenate([[v_ach[0]], 0.5 * (v_ach[1:] + v_ach[:-1])])
    half_cda = 0.5 * ch["drag_coef"] * ch["frontal_area_square_meters"]
    booked = float(np.sum(np.array(hist["pwr_drag_watts"]) * dt) / np.sum(half_cda * v_mean**3 * dt))
    if abs(booked - air_density) > 1e-4 * air_density:
        raise SystemExit(f"FASTSim's drag used an air density of {booked}, not fastsim.Air's {air_density}")
    return {"battery_wh_per_km": battery_j / 3600.0 / dist_km, "distance_km": dist_km}, air_density


def vehicle_toml(key, veh, curve_file, rated_w, step_lower, air_density):
    ch = veh["chassis"]
    m = veh["mass_kilograms"]
    c0 = ch["wheel_rr_coef"] * m * GRAVITY
    c2 = 0.5 * air_density * ch["drag_coef"] * ch["frontal_area_square_meters"]
    eff = veh["pt_type"]["BEV"]["transmission"]["eff_interp"]
    eff = eff if isinstance(eff, (int, float)) else eff["Constant"]
    # FASTSim's machine is limited by its power alone: an envelope of that power from a base
    # speed of 500 rpm, to 30 000 rpm (any ratio then reaches the cycles).
    base_radps = 500.0 * np.pi / 30.0
    return f"""# FASTSim 3.1's "{CARS[key]}" as evld reads it (tools/fastsim_cars.py).
name = "{veh['name']}"

[mass]
vehicle_kg = {m!r}

[wheels]
count = {ch['num_wheels']}
radius_m = {ch['wheel_radius_meters']!r}
inertia_kgm2 = {ch['wheel_inertia_kilogram_square_meters']!r}

[motor]
inertia_kgm2 = 0.0

[transmission]
efficiency_pct = {100.0 * eff!r}

[road_load]
c0_n = {c0!r}
c1_n_per_mps = 0.0
c2_n_per_mps2 = {c2!r}

[accessories]
power_w = {veh['pwr_aux_base_watts']!r}

[battery]
capacity_ah = 1000.0
open_circuit_voltage_v = 400.0
internal_resistance_ohm = 0.0
initial_soc_pct = 50.0

[[motors]]
gear_ratio = 9.0
power_curve = "{curve_file}"
rated_power_kw = {rated_w / 1000.0!r}
curve_interpolation = "{'step-lower' if step_lower else 'linear'}"
curve_generating = "signed"
peak_torque_nm = {rated_w / base_radps!r}
top_speed_rpm = 30000.0
"""


def main(out_dir, cycles):
    results = {}
    for key, resource in CARS.items():
        veh = prepared(resource)
        grid, values, step_lower, rated_w = curve_of(veh)
        curve_file = f"{key}_curve.csv"
        with open(os.path.join(out_dir, curve_file), "w") as f:
            f.write("power_fraction,efficiency\n")
            for g, v in zip(grid, values):
                f.write(f"{g!r},{v!r}\n")
        results[key] = {}
        for path in cycles:
            stem = os.path.splitext(os.path.basename(path))[0]
            results[key][stem], air_density = run(veh, *read_cycle(path))
        with open(os.path.join(out_dir, f"{key}.toml"), "w") as f:
            f.write(vehicle_toml(key, veh, curve_file, rated_w, step_lower, air_density))
    print(json.dumps(results))


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2:])
