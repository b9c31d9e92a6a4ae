//! Bundled data, parsed without evld-io (which depends on this crate).
#![allow(dead_code, missing_docs)]

use evld_sim::{DriveCycle, LossModel, Motor, MotorEnvelope};

fn rows(text: &str) -> impl Iterator<Item = (f64, f64)> + '_ {
    text.lines().skip(1).filter(|l| !l.trim().is_empty()).map(|l| {
        let mut it = l.split(',').map(|x| x.trim().parse::<f64>().unwrap());
        (it.next().unwrap(), it.next().unwrap())
    })
}

pub fn cycle(name: &str) -> DriveCycle {
    let path = format!("{}/../../data/cycles/{name}.csv", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(path).unwrap();
    let (t, v): (Vec<f64>, Vec<f64>) = rows(&text).map(|(t, v)| (t, v / 3.6)).unzip();
    DriveCycle::new(name, t, v).unwrap()
}

pub fn standin_motor() -> Motor {
    let text = include_str!("../../../data/motors/s3m3_standin_envelope.csv");
    let (w, t): (Vec<f64>, Vec<f64>) = rows(text).map(|(n, t)| (n * std::f64::consts::PI / 30.0, t)).unzip();
    Motor { envelope: MotorEnvelope::new(w, t).unwrap(), losses: LossModel::THESIS.into() }
}

pub const CYCLES: [&str; 6] = ["wltc_class3b", "wltc_class3a", "nedc", "udds", "hwfet", "us06"];

/// A motor that gives `peak_torque_nm` up to `power_w`/`peak_torque_nm` and `power_w` above,
/// to `top_rpm` (the thesis's losses).
pub fn ct_cp_motor(peak_torque_nm: f64, power_w: f64, top_rpm: f64) -> Motor {
    let base_radps = power_w / peak_torque_nm;
    let top_radps = top_rpm * std::f64::consts::PI / 30.0;
    let mut w = vec![0.0, base_radps];
    let mut t = vec![peak_torque_nm, peak_torque_nm];
    for i in 1..=20 {
        let x = base_radps + (top_radps - base_radps) * f64::from(i) / 20.0;
        w.push(x);
        t.push(power_w / x);
    }
    Motor { envelope: MotorEnvelope::new(w, t).unwrap(), losses: LossModel::THESIS.into() }
}

/// The thesis car with another mass, gear ratio and wheel, its road load scaled with the
/// mass (rolling) and frontal area (drag); the default driver.
pub fn car(mass_kg: f64, gear_ratio: f64, frontal_area_m2: f64) -> evld_sim::Vehicle {
    let mut p = evld_sim::thesis_city_car();
    let mass_ratio = mass_kg / p.mass_kg;
    p.name = format!("{mass_kg:.0} kg car");
    p.mass_kg = mass_kg;
    p.gear_ratio = gear_ratio;
    p.wheel_radius_m = 0.33;
    p.road_load.c0_n *= mass_ratio;
    p.road_load.c2_n_per_mps2 = 6.5e-6 * mass_kg * 9.81 + 0.5 * 1.184 * 0.29 * frontal_area_m2;
    evld_sim::Vehicle::new(p).unwrap()
}

/// The vehicles and motors of the physics tests: the thesis car with the stand-in, a 1.9 t
/// car with a 130 kW motor (gear ratio 9.1), a 1.2 t car with a 50 kW motor.
pub fn vehicles_and_motors() -> Vec<(String, evld_sim::Vehicle, Motor)> {
    vec![
        (
            "thesis car, stand-in".to_owned(),
            evld_sim::Vehicle::new(evld_sim::thesis_city_car()).unwrap(),
            standin_motor(),
        ),
        ("1.9 t, 130 kW".to_owned(), car(1900.0, 9.1, 2.4), ct_cp_motor(325.0, 130e3, 14_000.0)),
        ("1.2 t, 50 kW".to_owned(), car(1200.0, 8.0, 2.1), ct_cp_motor(200.0, 50e3, 12_000.0)),
    ]
}
