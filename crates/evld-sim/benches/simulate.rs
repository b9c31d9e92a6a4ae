//! One WLTC class 3b run (1801 samples) of each EV model: `simulate`, whose trace holds every
//! sample's record (trace.csv's rows: driver, forces, motor, battery, state of charge), and
//! the same run with its summary (`…_with_summary`, what `evld simulate` computes).
//!
//! `cargo bench -p evld-sim --bench simulate`

use criterion::{Criterion, criterion_group, criterion_main};
use evld_sim::{DriverModel, Mode, SimSettings, Summary, Vehicle, simulate, thesis_city_car};
use std::hint::black_box;

#[path = "../tests/common.rs"]
mod common;

fn bench(c: &mut Criterion) {
    let cycle = common::cycle("wltc_class3b");
    let motor = common::standin_motor();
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
