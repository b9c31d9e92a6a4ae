//! Reference behaviour on the bundled data: the thesis's Table 5 figures, energy balance,
//! coast-down against the analytic solution.

mod common;

use approx::assert_relative_eq;
use evld_sim::{
    DriverModel, FeedForward, Limit, Mode, SimSettings, Summary, Vehicle, coast_down, simulate,
    thesis_city_car,
};

fn settings(driver: DriverModel, mode: Mode) -> SimSettings {
    SimSettings { driver, mode, ..SimSettings::default() }
}

/// The thesis's Table 5 (EV Model 1, WLTC class 3b) and its Model 2 total loss, reproduced
/// by `--thesis` on the stand-in motor (whose envelope was inferred from these figures).
#[test]
fn thesis_mode_reproduces_table_5() {
    let vehicle = Vehicle::new(thesis_city_car()).unwrap();
    let motor = common::standin_motor();
    let cycle = common::cycle("wltc_class3b");
    let pedal = Summary::of(
        &simulate(&vehicle, &motor, &cycle, &settings(DriverModel::Pedal, Mode::Thesis)).unwrap(),
    );
    assert_relative_eq!(pedal.max_speed_mps * 3.6, 117.1, max_relative = 0.01);
    assert_relative_eq!(pedal.max_pid_error_mps, 3.96, max_relative = 0.01);
    assert_relative_eq!(pedal.max_battery_power_w, 30_700.0, max_relative = 0.01);
    assert_relative_eq!(pedal.max_motor_power_w, 28_000.0, max_relative = 0.01);
    assert_relative_eq!(pedal.max_total_loss_w, 2984.0, max_relative = 0.01);
    assert_relative_eq!(pedal.max_iron_loss_w, 1508.6, max_relative = 0.01);
    let force = Summary::of(
        &simulate(&vehicle, &motor, &cycle, &settings(DriverModel::Force, Mode::Thesis)).unwrap(),
    );
    assert_relative_eq!(force.max_total_loss_w, 2864.7, max_relative = 0.01);
}

#[test]
fn wltc_saturates_at_the_envelope_in_the_extra_high_phase() {
    let vehicle = Vehicle::new(thesis_city_car()).unwrap();
    let motor = common::standin_motor();
    let cycle = common::cycle("wltc_class3b");
    let tau = vehicle.tau_per_m();
    for mode in [Mode::Physics, Mode::Thesis] {
        for driver in [DriverModel::Pedal, DriverModel::Force] {
            let trace = simulate(&vehicle, &motor, &cycle, &settings(driver, mode)).unwrap();
            let steps: Vec<_> = trace.steps().collect();
            let s = Summary::of(&trace);
            let context = format!("{mode:?} {driver:?}");
            // The envelope's peak torque is reached, and with it the peak copper loss and force.
            assert_relative_eq!(s.max_tractive_torque_nm, 80.874, max_relative = 0.002);
            assert_relative_eq!(s.max_copper_loss_w, 0.35 * 80.874 * 80.874, max_relative = 0.004);
            assert_relative_eq!(s.max_tractive_force_n, 80.874 * tau * 0.98, max_relative = 0.002);
            assert!((s.max_tractive_force_n - 2448.9).abs() < 5.0, "{context}: {}", s.max_tractive_force_n);
            // The motor cannot follow the extra-high phase (1477–1800 s).
            let extra_high_limited =
                steps.iter().filter(|r| r.time_s > 1477.0 && r.limit == Limit::Traction).count();
            assert!(extra_high_limited >= 60, "{context}: {extra_high_limited} limited steps after 1477 s");
            // and so tops out below the cycle's 131.3 km/h, near the thesis's 117.1 km/h.
            assert!(s.max_speed_mps * 3.6 < 120.0 && s.max_speed_mps * 3.6 > 115.0, "{context}");
        }
    }
}

/// With the thesis's gains at 1 Hz the PID lags the reference by about one sample in
/// accelerations (the thesis reports a maximum PID error of 3.96 m/s). These bounds hold the
/// tracking quality evld measures; `evld tune` is where it improves.
#[test]
fn tracking_error_where_the_motor_is_not_limited() {
    let vehicle = Vehicle::new(thesis_city_car()).unwrap();
    let motor = common::standin_motor();
    let cycle = common::cycle("wltc_class3b");
    for (driver, rms_bound_mps, max_bound_mps) in
        [(DriverModel::Pedal, 0.60, 2.6), (DriverModel::Force, 0.35, 1.75)]
    {
        let trace = simulate(&vehicle, &motor, &cycle, &settings(driver, Mode::Physics)).unwrap();
        let steps: Vec<_> = trace.steps().collect();
        let s = Summary::of(&trace);
        let max_error = steps
            .iter()
            .filter(|r| r.limit == Limit::None)
            .map(|r| r.speed_error_mps.abs())
            .fold(0.0, f64::max);
        assert!(s.rms_error_unlimited_mps < rms_bound_mps, "{driver:?}: rms {}", s.rms_error_unlimited_mps);
        assert!(max_error < max_bound_mps, "{driver:?}: max {max_error}");
        // Cruising: where the reference has been constant for 5 s, within 1 km/h.
        let speeds = cycle.speed_mps();
        for (k, r) in steps.iter().enumerate().skip(5) {
            let steady = speeds[k - 5..=k].windows(2).all(|w| (w[1] - w[0]).abs() < 1e-9);
            if steady && r.limit == Limit::None && r.reference_speed_mps > 0.0 {
                assert!(
                    r.speed_error_mps.abs() < 1.0 / 3.6,
                    "{driver:?} at {} s: {}",
                    r.time_s,
                    r.speed_error_mps
                );
            }
        }
    }
}

/// The criterion, "within 1 km/h of the reference wherever no limit is flagged", is
/// met by a driver who also feeds forward the reference's next acceleration (not in the
/// thesis). Model 2 meets it at every sample except the first after a limit releases (a
/// speed deficit cannot vanish in one sample); Model 1 wherever the motor has not been
/// limited yet (the first 1477 s of WLTC 3b): after the extra-high phase's limits its pedal
/// authority, Kp·F_ach/100 with F_ach falling as 1/v, recovers in seconds, not one sample.
#[test]
fn an_inertial_feed_forward_tracks_within_1_kmh_where_no_limit_is_flagged() {
    let vehicle = Vehicle::new(thesis_city_car()).unwrap();
    let motor = common::standin_motor();
    let cycle = common::cycle("wltc_class3b");
    let kmh = 1.0 / 3.6;
    for driver in [DriverModel::Pedal, DriverModel::Force] {
        let with =
            SimSettings { feed_forward: FeedForward::RoadLoadAndInertia, ..settings(driver, Mode::Physics) };
        let trace = simulate(&vehicle, &motor, &cycle, &with).unwrap();
        let steps: Vec<_> = trace.steps().collect();
        let first_limit_s = steps.iter().find(|r| r.limit != Limit::None).map_or(f64::INFINITY, |r| r.time_s);
        assert!(first_limit_s > 1400.0, "{driver:?}: first limit at {first_limit_s} s");
        for (k, r) in steps.iter().enumerate() {
            let after_limit = k > 0 && steps[k - 1].limit != Limit::None;
            let checked = match driver {
                DriverModel::Force => r.limit == Limit::None && !after_limit,
                DriverModel::Pedal => r.time_s < first_limit_s,
            };
            if checked {
                assert!(
                    r.speed_error_mps.abs() <= kmh,
                    "{driver:?} at {} s: {} km/h",
                    r.time_s,
                    r.speed_error_mps * 3.6
                );
            }
        }
        // And it is far better than the thesis's road-load-only driver overall.
        let without = simulate(&vehicle, &motor, &cycle, &settings(driver, Mode::Physics)).unwrap();
        let (a, b) = (Summary::of(&trace), Summary::of(&without));
        assert!(a.rms_error_unlimited_mps < 0.25 * b.rms_error_unlimited_mps, "{driver:?}: {a:?} vs {b:?}");
    }
}

#[test]
fn coast_down_matches_the_analytic_solution() {
    let vehicle = Vehicle::new(thesis_city_car()).unwrap();
    let road = *vehicle.road_load();
    let (a, b, m) = (road.c0_n, road.c2_n_per_mps2, vehicle.equivalent_mass_kg());
    let v0 = 100.0 / 3.6;
    let dt = 0.1;
    let speeds = coast_down(&vehicle, v0, dt, 60.0);
    // m dv/dt = -(a + b v²)  =>  v(t) = √(a/b)·tan(atan(v0·√(b/a)) − √(ab)/m·t)
    let k = (a / b).sqrt();
    let phase0 = (v0 / k).atan();
    for (i, v) in speeds.iter().enumerate() {
        let t = i as f64 * dt;
        let exact = k * (phase0 - (a * b).sqrt() / m * t).tan();
        assert!(exact > 0.0);
        assert_relative_eq!(*v, exact, max_relative = 0.005);
    }
}

/// Battery energy is motor power plus loss, and the wheel work is the kinetic energy change
/// plus the road-load work, on every bundled cycle with both models in both modes.
#[test]
fn energy_balance_on_every_cycle() {
    let vehicle = Vehicle::new(thesis_city_car()).unwrap();
    let motor = common::standin_motor();
    let m = vehicle.equivalent_mass_kg();
    for name in common::CYCLES {
        let cycle = common::cycle(name);
        for mode in [Mode::Physics, Mode::Thesis] {
            for driver in [DriverModel::Pedal, DriverModel::Force] {
                let trace = simulate(&vehicle, &motor, &cycle, &settings(driver, mode)).unwrap();
                let steps: Vec<_> = trace.steps().collect();
                assert_eq!(steps.len(), cycle.len());
                let (mut battery_j, mut motor_j, mut wheel_j, mut road_j) = (0.0, 0.0, 0.0, 0.0);
                for (w, dt) in steps.windows(2).zip(trace.step_durations_s()) {
                    let (r, next) = (&w[0], &w[1]);
                    battery_j += r.battery_power_w * dt;
                    motor_j += (r.mechanical_power_w + r.losses.total_w) * dt;
                    // The step's force acts over the step's mean speed.
                    let mean_speed = 0.5 * (r.speed_mps + next.speed_mps);
                    wheel_j += r.applied_force_n * mean_speed * dt;
                    road_j += r.road_load_n * mean_speed * dt;
                }
                assert_relative_eq!(battery_j, motor_j, max_relative = 1e-9);
                let first = steps[0].speed_mps;
                let last = steps[steps.len() - 1].speed_mps;
                let kinetic_j = 0.5 * m * (last * last - first * first);
                assert_relative_eq!(wheel_j, kinetic_j + road_j, max_relative = 0.01);
                assert!(wheel_j.is_finite() && road_j > 0.0, "{name} {mode:?} {driver:?}");
            }
        }
    }
}

#[test]
fn physics_mode_does_not_creep_at_standstill() {
    let vehicle = Vehicle::new(thesis_city_car()).unwrap();
    let motor = common::standin_motor();
    let cycle = common::cycle("wltc_class3b");
    let trace = simulate(&vehicle, &motor, &cycle, &settings(DriverModel::Pedal, Mode::Physics)).unwrap();
    let steps: Vec<_> = trace.steps().collect();
    // WLTC 3b idles for the first 11 s.
    for r in &steps[..11] {
        assert!(r.speed_mps.abs() < 1e-12 && r.torque_nm.abs() < 1e-12 && r.losses.total_w.abs() < 1e-12);
    }
}
