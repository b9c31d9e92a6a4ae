//! PID auto-tuning: the tuned gains beat the thesis's on WLTC 3b and US06 for both models.

mod common;

use evld_sim::{
    DriverModel, Mode, SimSettings, TuneSettings, Vehicle, thesis_city_car, tracking_score, tune_pid,
};

#[test]
fn tuned_gains_beat_the_thesis_gains_on_wltc_and_us06_for_both_models() {
    let vehicle = Vehicle::new(thesis_city_car()).unwrap();
    let motor = common::standin_motor();
    for name in ["wltc_class3b", "us06"] {
        let cycles = [common::cycle(name)];
        for driver in [DriverModel::Pedal, DriverModel::Force] {
            let settings = TuneSettings {
                sim: SimSettings { driver, mode: Mode::Physics, ..SimSettings::default() },
                ..TuneSettings::default()
            };
            let result = tune_pid(&vehicle, &motor, &cycles, &settings).unwrap();
            let (s, t) = (&result.start_score, &result.tuned_score);
            println!(
                "{name} {driver:?}: {:?} -> {:?}; cost {:.4} -> {:.4}; rms {:.4} -> {:.4}",
                result.start, result.tuned, s.cost, t.cost, s.rms_error_mps, t.rms_error_mps
            );
            assert!(
                t.cost < s.cost,
                "{name} {driver:?}: tuned cost {} does not beat the thesis's {}",
                t.cost,
                s.cost
            );
            assert!(t.rms_error_mps < s.rms_error_mps, "{name} {driver:?}: tracking got worse");
            // The reported score is the score of the reported gains.
            let again = tracking_score(&vehicle, &motor, &cycles, &settings, result.tuned).unwrap();
            assert!((again.cost - t.cost).abs() < 1e-12);
        }
    }
}
