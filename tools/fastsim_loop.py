#!/usr/bin/env python3
"""FASTSim in the loop: the thesis car as FASTSim 3's BEV, with the motor curve evld exported.

    python tools/fastsim_loop.py FASTSIM_YAML CYCLE_CSV

FASTSIM_YAML is `evld export FIT.json --to fastsim` (mc_max_kw, mc_pwr_out_perc, mc_eff_map),
or `--to fastsim3` (a whole FASTSim 3 vehicle file, loaded by `fastsim.Vehicle.from_file` with
its electric machine as written, the rest of the car then set as below);
CYCLE_CSV a cycle as evld reads it (time_s, speed_kmh). The vehicle is FASTSim's bundled
2022 Renault Zoe BEV with the thesis car's numbers put in (data/vehicles/thesis_city_car.toml):
mass 1000 kg, wheel radius 0.2806 m, four wheels of 0.707 kg m², drag coefficient 0.41 on
1.7 m², the constant rolling coefficient that rolls the car's f0 + f2·v² energy over the cycle,
transmission 98 %, no auxiliary load, a battery of efficiency 1 (evld's battery energy is the
motor's electrical energy). Prints JSON: FASTSim's motoring and regenerating cycle efficiencies
of the motor (mechanical out / electrical in; electrical out / mechanical in), its electrical
energy per km at the battery [Wh/km] and its distance [km]. Needs fastsim (pip install fastsim).
"""

import csv
import json
import sys

import fastsim as fsim
import numpy as np


def read_curve(path):
    fields = {}
    for line in open(path):
        if line.startswith("#") or ":" not in line:
            continue
        key, value = line.split(":", 1)
        value = value.strip()
        fields[key.strip()] = json.loads(value) if value.startswith("[") else float(value)
    if "fastsim3_pwr_out_frac" in fields:
        return fields["mc_max_kw"], fields["fastsim3_pwr_out_frac"], fields["fastsim3_eff"]
    fractions, eff = fields["mc_pwr_out_perc"], fields["mc_eff_map"]
    # One curve for both directions: mirrored onto the negative fractions.
    signed = [-f for f in reversed(fractions[1:])] + list(fractions)
    return fields["mc_max_kw"], signed, list(reversed(eff[1:])) + list(eff)


def is_vehicle_file(path):
    """Whether the YAML is a whole FASTSim 3 vehicle (a top-level `pt_type`), not a curve."""
    return any(line.startswith("pt_type:") for line in open(path))


def main(curve_path, cycle_path):
    if is_vehicle_file(curve_path):
        # The machine as the file states it, read by FASTSim's own reader.
        veh = fsim.Vehicle.from_file(curve_path).to_dict()
        bev = veh["pt_type"]["BEV"]
    else:
        max_kw, signed, signed_eff = read_curve(curve_path)
        veh = fsim.Vehicle.from_resource("2022_Renault_Zoe_ZE50_R135.yaml").to_dict()
        bev = veh["pt_type"]["BEV"]
        em = bev["em"]
        # FASTSim 3 looks the efficiency up at the signed output-power fraction: the export's
        # curve per direction (regenerating below 0), or its one curve mirrored.
        em["eff_interp_achieved"]["data"]["grid"] = [signed]
        em["eff_interp_achieved"]["data"]["values"] = signed_eff
        # The efficiency at the largest input (the machine's limits): the driving side, mirrored.
        driving = [e for f, e in zip(signed, signed_eff) if f >= 0.0]
        mirrored = list(reversed(driving[1:])) + driving
        em["eff_interp_at_max_input"]["data"]["grid"] = [[f / e for f, e in zip(signed, mirrored)]]
        em["eff_interp_at_max_input"]["data"]["values"] = mirrored
        em["pwr_out_max_watts"] = max_kw * 1000.0
    bev["transmission"]["eff_interp"] = 0.98
    bev["res"]["eff_interp"] = {"Constant": 1.0}
    ch = veh["chassis"]
    ch["drag_coef"] = 0.41
    ch["frontal_area_square_meters"] = 1.7
    ch["wheel_rr_coef"] = None  # set below, from the cycle
    ch["wheel_inertia_kilogram_square_meters"] = 0.707
    ch["wheel_radius_meters"] = 0.2806
    ch["num_wheels"] = 4
    ch["glider_mass_kilograms"] = None
    ch["cargo_mass_kilograms"] = None
    veh["mass_kilograms"] = 1000.0
    veh["pwr_aux_base_watts"] = 0.0

    time_s, speed_mps = [], []
    with open(cycle_path, newline="") as f:
        rows = [r for r in csv.reader(f) if r and not r[0].startswith("#")]
    header = [h.strip().lower() for h in rows[0]]
    for r in rows[1:]:
        row = dict(zip(header, r))
        time_s.append(float(row["time_s"]))
        speed_mps.append(float(row["speed_kmh"]) / 3.6 if "speed_kmh" in row else float(row["speed_mps"]))
    # FASTSim's rolling coefficient is constant; the thesis car's is f0 + f2·v². The constant
    # that rolls the same energy over this cycle: f0 + f2·sum(v³)/sum(v) (the force weighted by
    # the distance it acts over).
    v = np.array(speed_mps)
    f2 = 6.5e-6
    f0 = 0.018 - f2 * (80.0 / 3.6) ** 2
    veh["chassis"]["wheel_rr_coef"] = float(f0 + f2 * np.sum(v ** 3) / np.sum(v))
    vehicle = fsim.Vehicle.from_dict(veh)
    cycle = fsim.Cycle.from_dict({"time_seconds": time_s, "speed_meters_per_second": speed_mps})
    # The car's motor may not follow the cycle at its limits (evld's run says so too): FASTSim
    # then drives what it can, as evld does.
    params = fsim.SimDrive(vehicle, cycle).to_dict()["sim_params"]
    params["trace_miss_opts"] = "Allow"
    sd = fsim.SimDrive(vehicle, cycle, fsim.SimParams.from_dict(params))
    sd.run()
    out = sd.to_dict()
    hist = out["veh"]["pt_type"]["BEV"]["em"]["history"]
    mech = np.array(hist["pwr_mech_prop_out_watts"])
    elec = np.array(hist["pwr_elec_prop_in_watts"])
    dt = np.diff(np.array(time_s), prepend=time_s[0])
    drive = mech > 0
    regen = mech < 0
    res_hist = out["veh"]["pt_type"]["BEV"]["res"]["history"]
    battery_j = float(np.sum(np.array(res_hist["pwr_out_electrical_watts"]) * dt))
    dist_km = out["veh"]["state"]["dist_meters"] / 1000.0
    print(json.dumps({
        "motoring_efficiency": float(np.sum(mech[drive] * dt[drive]) / np.sum(elec[drive] * dt[drive])),
        "regenerating_efficiency": float(np.sum(elec[regen] * dt[regen]) / np.sum(mech[regen] * dt[regen])),
        "battery_wh_per_km": battery_j / 3600.0 / dist_km,
        "distance_km": dist_km,
    }))


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
