//! The default driver follows WLTC 3b with the public real motors (their envelopes, the
//! thesis's losses for the dynamics) in the thesis car and in two bigger cars, both models:
//! RMS speed error over unlimited steps, distance against the cycle's, trace-miss checks.

mod common;

use evld_sim::{
    DriverModel, FeedForward, Mode, Motor, MotorEnvelope, SimSettings, Summary, TraceCheck, TraceMiss,
    TraceTolerances, Vehicle, VehicleParams, simulate,
};

/// A car of `params`, its gear ratio lowered so that the envelope's top speed covers the
/// cycle's top speed with a 5 % margin (as calibrate's cycle check does).
fn geared(mut params: VehicleParams, envelope: &MotorEnvelope, top_speed_mps: f64) -> Vehicle {
    let tau = params.gear_ratio / params.wheel_radius_m;
    let needed_radps = 1.05 * tau * top_speed_mps;
    if needed_radps > envelope.max_speed_radps() {
        params.gear_ratio *= envelope.max_speed_radps() / needed_radps;
    }
    Vehicle::new(params).unwrap()
}

fn cars() -> Vec<(&'static str, VehicleParams)> {
    let thesis = evld_sim::thesis_city_car();
    let mut heavy = thesis.clone();
    heavy.name = "1.9 t".into();
    heavy.mass_kg = 1900.0;
    heavy.gear_ratio = 9.1;
    heavy.wheel_radius_m = 0.33;
    heavy.road_load.c0_n *= 1.9;
    heavy.road_load.c2_n_per_mps2 = 6.5e-6 * 1900.0 * 9.81 + 0.5 * 1.184 * 0.29 * 2.4;
    let mut light = heavy.clone();
    light.name = "1.2 t".into();
    light.mass_kg = 1200.0;
    light.gear_ratio = 8.0;
    light.road_load.c0_n = thesis.road_load.c0_n * 1.2;
    light.road_load.c2_n_per_mps2 = 6.5e-6 * 1200.0 * 9.81 + 0.5 * 1.184 * 0.29 * 2.1;
    vec![("thesis car", thesis), ("1.9 t car", heavy), ("1.2 t car", light)]
}

#[test]
fn the_default_driver_follows_wltc_with_every_public_motor_in_every_car() {
    let cycle = evld_io::read_cycle(&common::data("data/cycles/wltc_class3b.csv")).unwrap();
    let public = common::data("data/motors/public");
    let mut envelopes: Vec<_> = std::fs::read_dir(&public)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.to_string_lossy().ends_with("_envelope.csv"))
        .collect();
    envelopes.sort();
    assert!(envelopes.len() >= 6, "{envelopes:?}");
    let (mut failures, mut followed) = (Vec::new(), 0);
    for path in &envelopes {
        let envelope = evld_io::read_envelope(path).unwrap();
        let motor = Motor { envelope: envelope.clone(), losses: evld_sim::LossModel::THESIS.into() };
        for (car_name, params) in cars() {
            let vehicle = geared(params, &envelope, cycle.max_speed_mps());
            for driver in [DriverModel::Pedal, DriverModel::Force] {
                for feed_forward in [FeedForward::RoadLoad, FeedForward::RoadLoadAndInertia] {
                    let settings = SimSettings { driver, mode: Mode::Physics, feed_forward };
                    let trace = simulate(&vehicle, &motor, &cycle, &settings).unwrap();
                    let s = Summary::of(&trace);
                    let check = TraceCheck::of(&trace, TraceTolerances::default());
                    let name = path.file_name().unwrap().to_string_lossy();
                    let line = format!(
                        "{name} in the {car_name} (gear {:.2}), Model {}, {feed_forward:?}: RMS {:.3} m/s, distance {:+.2} %, {:.1} % of the unlimited time off by 2 km/h, {} limited steps, {:.1} Wh/km",
                        vehicle.params().gear_ratio,
                        driver.number(),
                        s.rms_error_unlimited_mps,
                        100.0 * check.distance_error_frac,
                        100.0 * check.time_off_trace_frac(),
                        s.limited_steps,
                        s.consumption_j_per_m / 3.6
                    );
                    println!("{line}");
                    let misses = check.misses();
                    // A motor with the power the cycle needs (at a limit under 2 % of the
                    // time) follows it: its distance within 1 % and an RMS speed error over the
                    // unlimited steps of at most 0.6 m/s (the thesis car's own level is 0.56:
                    // the thesis's driver, road-load feed-forward, lags the reference by about a
                    // sample); a driver who reads the trace ahead also stays within 2 km/h
                    // outside the limits. (A motor without the power falls short of the cycle
                    // at its limits: a physical result, which the trace check reports;
                    // `simulate_warns_when_the_car_cannot_follow_the_cycle`.)
                    let powerful = (s.limited_steps as f64) < 0.02 * trace.len() as f64;
                    let rms_limit = 0.6;
                    let ok = if powerful {
                        followed += 1;
                        check.distance_error_frac.abs() <= 0.01
                            && s.rms_error_unlimited_mps <= rms_limit
                            && (feed_forward == FeedForward::RoadLoad
                                || !misses.contains(&TraceMiss::TimeOffTrace))
                    } else {
                        true
                    };
                    if !ok {
                        failures.push(line);
                    }
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert!(followed >= 20, "only {followed} runs had the motor for the cycle");
}
