//! One WLTC class 3b run (1801 samples) of each EV model: `simulate`, whose trace holds every
//! sample's record (trace.csv's rows: driver, forces, motor, battery, state of charge), and
//! the same run with its summary (`…_with_summary`, what `evld simulate` computes).
//!
//! `cargo bench -p evld-sim --bench simulate`

use criterion::{Criterion, criterion_group, criterion_main};
use evld_sim::{
    DriveCycle, DriverModel, LossModel, Mode, Motor, MotorEnvelope, SimSettings, Summary, Vehicle, simulate,
    thesis_city_car,
};
use std::hint::black_box;

fn rows(text: &str) -> Vec<(f64, f64)> {
    text.lines()
        .skip(1)
        .filter_map(|l| {
            let (a, b) = l.split_once(',')?;
            Some((a.trim().parse().ok()?, b.trim().parse().ok()?))
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let (t, v): (Vec<f64>, Vec<f64>) = rows(include_str!("../../../data/cycles/wltc_class3b.csv"))
        .into_iter()
        .map(|(t, v)| (t, v / 3.6))
        .unzip();
    let cycle = DriveCycle::new("wltc_class3b", t, v).unwrap();
    let (w, tq): (Vec<f64>, Vec<f64>) = rows(include_str!("../../../data/motors/s3m3_standin_envelope.csv"))
        .into_iter()
        .map(|(n, t)| (n * std::f64::consts::PI / 30.0, t))
        .unzip();
    let motor = Motor { envelope: MotorEnvelope::new(w, tq).unwrap(), losses: LossModel::THESIS };
    let vehicle = Vehicle::new(thesis_city_car()).unwrap();
    for (name, driver) in [("model1_pedal", DriverModel::Pedal), ("model2_force", DriverModel::Force)] {
        let settings = SimSettings { driver, mode: Mode::Physics, ..SimSettings::default() };
        c.bench_function(&format!("wltc3b_{name}"), |b| {
            b.iter(|| {
                let trace = simulate(&vehicle, &motor, black_box(&cycle), &settings).unwrap();
                black_box(trace.records().len())
            });
        });
        c.bench_function(&format!("wltc3b_{name}_with_summary"), |b| {
            b.iter(|| {
                let trace = simulate(&vehicle, &motor, black_box(&cycle), &settings).unwrap();
                black_box(Summary::of(&trace))
            });
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
