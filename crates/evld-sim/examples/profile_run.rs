//! 200 WLTC class 3b runs of EV Model 1 (physics, records kept): a fixed workload for
//! instruction counts, which stay the same from run to run where timings on a shared machine
//! do not:
//!
//! ```text
//! cargo build --release -p evld-sim --example profile_run
//! valgrind --tool=cachegrind --branch-sim=yes --cache-sim=no target/release/examples/profile_run
//! ```
#![allow(missing_docs)]

#[path = "../tests/common.rs"]
mod common;

use evld_sim::{SimSettings, Vehicle, simulate, thesis_city_car};

fn main() {
    let cycle = common::cycle("wltc_class3b");
    let motor = common::standin_motor();
    let vehicle = Vehicle::new(thesis_city_car()).unwrap();
    let settings = SimSettings::default();
    let mut final_soc_sum = 0.0;
    for _ in 0..200 {
        let trace = simulate(&vehicle, &motor, &cycle, &settings).unwrap();
        final_soc_sum += trace.records().last().map_or(0.0, |r| r.soc_frac);
    }
    println!("{final_soc_sum}");
}
