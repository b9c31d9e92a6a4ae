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
    Motor { envelope: MotorEnvelope::new(w, t).unwrap(), losses: LossModel::THESIS }
}

pub const CYCLES: [&str; 6] = ["wltc_class3b", "wltc_class3a", "nedc", "udds", "hwfet", "us06"];
