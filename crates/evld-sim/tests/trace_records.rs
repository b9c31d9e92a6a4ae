//! The trace holds every sample's record as the run computed it, and the summary is a function
//! of the records in four interleaved lanes. These tests recount the summary from the records
//! with the straightforward definitions (sequential sums), so a summary that differs from its
//! records beyond rounding fails here.

// Exact agreement is what these tests check.
#![allow(clippy::float_cmp)]

mod common;

use evld_sim::{
    DriveCycle, DriverModel, FeedForward, Limit, LossModel, Mode, Motor, STANDSTILL_SPEED_MPS, SimSettings,
    SimTrace, Summary, Vehicle, simulate, thesis_city_car,
};

/// The summary recounted, with the size of the one sum whose terms change sign.
struct Recount {
    summary: Summary,
    /// Σ |P_batt|·Δt: the battery energy's rounding error is relative to this, not to the
    /// result (a short cycle that regenerates about what it spends sums to nearly zero).
    battery_energy_magnitude_j: f64,
}

/// The summary's definitions, sample by sample over the records.
fn recount(trace: &SimTrace, vehicle: &Vehicle) -> Recount {
    let steps: Vec<_> = trace.steps().collect();
    let dts: Vec<f64> = trace.step_durations_s().collect();
    let max =
        |f: &dyn Fn(&evld_sim::StepRecord) -> f64, start: f64| steps.iter().map(f).fold(start, f64::max);
    let sum = |f: &dyn Fn(&evld_sim::StepRecord) -> f64| {
        steps.iter().zip(&dts).map(|(s, dt)| f(s) * dt).sum::<f64>()
    };
    let unlimited: Vec<_> = steps.iter().filter(|s| s.limit == Limit::None).collect();
    // Each step's mean speed times its duration (the trapezoid of the samples, except in a
    // step that ends in a stop, where it is the stopping distance).
    let distance_m = sum(&|s| s.step_mean_speed_mps);
    let battery_energy_j = sum(&|s| s.battery_power_w);
    let traction = steps.iter().filter(|s| s.limit == Limit::Traction).count();
    let braking = steps.iter().filter(|s| s.limit == Limit::Braking).count();
    // Defined as 0 (and no range) for a cycle that goes nowhere.
    let consumption_j_per_m = if distance_m > 0.0 { battery_energy_j / distance_m } else { 0.0 };
    // The cells give the terminal energy plus R·I² (the range's energy); the charger's
    // efficiency is 1 and no accessory runs in these cars.
    let resistance_ohm = vehicle.battery().internal_resistance_ohm;
    let cells_energy_j = battery_energy_j + sum(&|s| resistance_ohm * s.battery_current_a.powi(2));
    let cells_j_per_m = if distance_m > 0.0 { cells_energy_j / distance_m } else { 0.0 };
    let summary = Summary {
        max_speed_mps: max(&|s| s.speed_mps, 0.0),
        max_pid_error_mps: max(&|s| s.speed_error_mps, f64::NEG_INFINITY),
        // Defined as 0 when every sample is limited.
        rms_error_unlimited_mps: if unlimited.is_empty() {
            0.0
        } else {
            (unlimited.iter().map(|s| s.speed_error_mps.powi(2)).sum::<f64>() / unlimited.len() as f64).sqrt()
        },
        max_efficiency_frac: max(&|s| s.efficiency_frac.unwrap_or(0.0), 0.0),
        max_tractive_force_n: max(&|s| s.applied_force_n, 0.0),
        max_tractive_torque_nm: max(&|s| s.torque_nm, 0.0),
        max_battery_power_w: max(&|s| s.battery_power_w, 0.0),
        max_motor_power_w: max(&|s| s.mechanical_power_w, 0.0),
        max_copper_loss_w: max(&|s| s.losses.copper_w, 0.0),
        max_iron_loss_w: max(&|s| s.losses.iron_w, 0.0),
        max_windage_loss_w: max(&|s| s.losses.windage_w, 0.0),
        max_total_loss_w: max(&|s| s.losses.total_w, 0.0),
        battery_energy_j,
        regenerated_energy_j: -sum(&|s| s.battery_power_w.min(0.0)),
        loss_energy_j: sum(&|s| s.losses.total_w),
        distance_m,
        consumption_j_per_m,
        cells_energy_j,
        ac_energy_j: cells_energy_j,
        ac_consumption_j_per_m: cells_j_per_m,
        accessory_energy_j: 0.0,
        friction_brake_energy_j: 0.0,
        battery_internal_loss_j: cells_energy_j - battery_energy_j,
        // These runs are on level roads.
        grade_energy_j: 0.0,
        limited_steps: traction + braking,
        traction_limited_steps: traction,
        braking_limited_steps: braking,
        first_traction_limit_s: steps.iter().find(|s| s.limit == Limit::Traction).map(|s| s.time_s),
        final_soc_frac: steps.last().map_or(0.0, |s| s.soc_frac),
        range_m: (cells_j_per_m > 0.0).then(|| vehicle.battery().capacity_j() / cells_j_per_m),
    };
    Recount { summary, battery_energy_magnitude_j: sum(&|s| s.battery_power_w.abs()) }
}

/// Maxima, counts and the state of charge agree exactly (the same values, compared). Sums
/// agree to 1e-12 of the size of their terms: the run adds them in four lanes, the recount
/// in sample order, so they differ by rounding, which for the battery energy (terms of both
/// signs) is relative to Σ |P_batt|·Δt. Consumption and range follow from it.
fn assert_agree(run: &Summary, recount: &Recount, vehicle: &Vehicle, context: &str) {
    let (count, magnitude_j) = (&recount.summary, recount.battery_energy_magnitude_j);
    let exact = [
        ("max_speed_mps", run.max_speed_mps, count.max_speed_mps),
        ("max_pid_error_mps", run.max_pid_error_mps, count.max_pid_error_mps),
        ("max_efficiency_frac", run.max_efficiency_frac, count.max_efficiency_frac),
        ("max_tractive_force_n", run.max_tractive_force_n, count.max_tractive_force_n),
        ("max_tractive_torque_nm", run.max_tractive_torque_nm, count.max_tractive_torque_nm),
        ("max_battery_power_w", run.max_battery_power_w, count.max_battery_power_w),
        ("max_motor_power_w", run.max_motor_power_w, count.max_motor_power_w),
        ("max_copper_loss_w", run.max_copper_loss_w, count.max_copper_loss_w),
        ("max_iron_loss_w", run.max_iron_loss_w, count.max_iron_loss_w),
        ("max_windage_loss_w", run.max_windage_loss_w, count.max_windage_loss_w),
        ("max_total_loss_w", run.max_total_loss_w, count.max_total_loss_w),
        ("final_soc_frac", run.final_soc_frac, count.final_soc_frac),
    ];
    for (name, a, b) in exact {
        assert!(a.to_bits() == b.to_bits() || (a == 0.0 && b == 0.0), "{context}: {name} {a} vs {b}");
    }
    let distance_m = count.distance_m.max(f64::MIN_POSITIVE);
    let consumption_scale = (magnitude_j / distance_m).max(count.consumption_j_per_m.abs());
    // The range as the consumption it implies (none: not positive), so that a consumption
    // that rounds to either side of zero compares as the small number it is.
    let capacity_j = vehicle.battery().capacity_j();
    let implied = |s: &Summary| s.range_m.map_or(0.0, |r| capacity_j / r);
    let close = [
        ("battery_energy_j", run.battery_energy_j, count.battery_energy_j, magnitude_j),
        (
            "regenerated_energy_j",
            run.regenerated_energy_j,
            count.regenerated_energy_j,
            count.regenerated_energy_j,
        ),
        ("loss_energy_j", run.loss_energy_j, count.loss_energy_j, count.loss_energy_j),
        ("distance_m", run.distance_m, count.distance_m, count.distance_m),
        ("consumption_j_per_m", run.consumption_j_per_m, count.consumption_j_per_m, consumption_scale),
        (
            "rms_error_unlimited_mps",
            run.rms_error_unlimited_mps,
            count.rms_error_unlimited_mps,
            count.rms_error_unlimited_mps,
        ),
        ("range as consumption", implied(run), implied(count), consumption_scale),
        ("cells_energy_j", run.cells_energy_j, count.cells_energy_j, magnitude_j),
        ("ac_energy_j", run.ac_energy_j, count.ac_energy_j, magnitude_j),
    ];
    for (name, a, b, scale) in close {
        assert!(
            (a - b).abs() <= 1e-12 * scale.max(1.0),
            "{context}: {name} {a} vs {b} (terms of size {scale})"
        );
    }
    assert_eq!(run.limited_steps, count.limited_steps, "{context}");
    assert_eq!(run.traction_limited_steps, count.traction_limited_steps, "{context}");
    assert_eq!(run.braking_limited_steps, count.braking_limited_steps, "{context}");
    assert_eq!(run.first_traction_limit_s, count.first_traction_limit_s, "{context}");
}

fn every_setting() -> Vec<SimSettings> {
    let mut all = Vec::new();
    for mode in [Mode::Physics, Mode::Thesis] {
        for driver in [DriverModel::Pedal, DriverModel::Force] {
            for feed_forward in [FeedForward::RoadLoad, FeedForward::RoadLoadAndInertia] {
                all.push(SimSettings { driver, mode, feed_forward });
            }
        }
    }
    all
}

#[test]
fn the_summary_is_the_recount_of_its_records_on_every_bundled_cycle() {
    let vehicle = Vehicle::new(thesis_city_car()).unwrap();
    let motor = common::standin_motor();
    for name in common::CYCLES {
        let cycle = common::cycle(name);
        for settings in every_setting() {
            let trace = simulate(&vehicle, &motor, &cycle, &settings).unwrap();
            assert_agree(
                &Summary::of(&trace),
                &recount(&trace, &vehicle),
                &vehicle,
                &format!("{name} {settings:?}"),
            );
        }
    }
}

/// The other evaluation paths: an iron exponent ≠ 1, a negative K_I or K_W and a battery
/// without internal resistance go sample by sample instead of in lanes; and the lanes with
/// a windage loss (whose maximum, as the iron loss's, the lane pass takes at the top speed).
#[test]
fn the_summary_is_the_recount_of_its_records_off_the_lane_path() {
    let mut params = thesis_city_car();
    params.battery.internal_resistance_ohm = 0.0;
    let ideal_battery = Vehicle::new(params).unwrap();
    let vehicle = Vehicle::new(thesis_city_car()).unwrap();
    let standin = common::standin_motor();
    let iron_1_5 = Motor {
        losses: LossModel { iron_exponent: 1.5, k_i: 0.1, k_w: 1e-7, ..LossModel::THESIS }.into(),
        ..standin.clone()
    };
    // Not physical, but a loss model the types accept: its largest iron and windage losses
    // are not at the top speed.
    let falling =
        Motor { losses: LossModel { k_i: -0.5, k_w: -1e-6, ..LossModel::THESIS }.into(), ..standin.clone() };
    let windage = Motor { losses: LossModel { k_w: 2e-7, ..LossModel::THESIS }.into(), ..standin.clone() };
    let cycle = common::cycle("wltc_class3b");
    for (vehicle, motor, what) in [
        (&ideal_battery, &standin, "R = 0"),
        (&vehicle, &iron_1_5, "i = 1.5"),
        (&vehicle, &falling, "K_I, K_W < 0"),
        (&vehicle, &standin, "lanes"),
        (&vehicle, &windage, "lanes, K_W > 0"),
    ] {
        for settings in every_setting() {
            let trace = simulate(vehicle, motor, &cycle, &settings).unwrap();
            assert_agree(
                &Summary::of(&trace),
                &recount(&trace, vehicle),
                vehicle,
                &format!("{what} {settings:?}"),
            );
        }
    }
}

/// A record per cycle sample, on the cycle's own times and speeds, and the records' own relations.
#[test]
fn records_follow_the_cycle_and_their_relations() {
    let vehicle = Vehicle::new(thesis_city_car()).unwrap();
    let motor = common::standin_motor();
    let cycle = common::cycle("us06");
    for settings in every_setting() {
        let trace = simulate(&vehicle, &motor, &cycle, &settings).unwrap();
        assert_eq!(trace.len(), cycle.len());
        assert_eq!(trace.steps().len(), cycle.len());
        for (k, (r, limit)) in trace.steps().zip(trace.limits()).enumerate() {
            assert_eq!(r.time_s, cycle.time_s()[k]);
            assert_eq!(r.reference_speed_mps, cycle.speed_mps()[k]);
            assert_eq!(r.limit, limit);
            // The records' own relations.
            assert_eq!(r.speed_error_mps, r.reference_speed_mps - r.speed_mps);
            assert_eq!(r.battery_power_w, r.mechanical_power_w + r.losses.total_w);
            let saturated = match r.limit {
                Limit::None => r.applied_force_n == r.demanded_force_n,
                Limit::Traction => {
                    r.applied_force_n == r.traction_limit_n && r.demanded_force_n > r.traction_limit_n
                }
                Limit::Braking => {
                    r.applied_force_n == -r.braking_limit_n && r.demanded_force_n < -r.braking_limit_n
                }
            };
            assert!(saturated, "{settings:?} at {} s: {r:?}", r.time_s);
        }
    }
}

/// Stopped with a stopped reference, the car stands: no traction, no losses, speed 0, in
/// physics mode with either feed-forward on every bundled cycle. (The inertial feed-forward
/// used to end stops at +1e-16 m/s, where the road-load feed-forward then held the car
/// "rolling" against C_0 with the motor's base loss on.)
#[test]
fn a_stopped_car_stands_still() {
    let vehicle = Vehicle::new(thesis_city_car()).unwrap();
    let motor = common::standin_motor();
    for name in common::CYCLES {
        let cycle: DriveCycle = common::cycle(name);
        for settings in every_setting().into_iter().filter(|s| s.mode == Mode::Physics) {
            let trace = simulate(&vehicle, &motor, &cycle, &settings).unwrap();
            let steps: Vec<_> = trace.steps().collect();
            for w in steps.windows(2) {
                let (r, next) = (&w[0], &w[1]);
                assert!(
                    r.speed_mps == 0.0 || r.speed_mps > STANDSTILL_SPEED_MPS,
                    "{name} {settings:?}: {r:?}"
                );
                if r.speed_mps <= STANDSTILL_SPEED_MPS
                    && r.reference_speed_mps == 0.0
                    && next.reference_speed_mps == 0.0
                {
                    assert!(
                        r.applied_force_n == 0.0 && r.losses.total_w == 0.0 && next.speed_mps == 0.0,
                        "{name} {settings:?} at {} s: {r:?}",
                        r.time_s
                    );
                }
            }
        }
    }
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]

    /// Any valid cycle, short ones too (the lane pass's last block holds 1 to 4 samples),
    /// with stops, any step: the summary is the recount of the records, in every setting.
    #[test]
    fn the_summary_is_the_recount_of_its_records_on_any_cycle(
        samples in proptest::collection::vec((0.05..3.0_f64, 0.0..25.0_f64, proptest::bool::weighted(0.2)), 1..80),
        c0 in 0.0..300.0_f64,
    ) {
        let (mut t, mut time, mut speed) = (0.0, vec![0.0], vec![0.0]);
        for (dt, v, stop) in samples {
            t += dt;
            time.push(t);
            speed.push(if stop { 0.0 } else { v });
        }
        let cycle = DriveCycle::new("random", time, speed).unwrap();
        let mut p = thesis_city_car();
        p.road_load.c0_n = c0;
        // Gains whose loop is stable up to the longest step here (3 s).
        p.pedal_gains = Some(evld_sim::PidGains { kp: 5.0, ki: 2.0, kd: 0.5 });
        p.force_gains = Some(evld_sim::PidGains { kp: 200.0, ki: 80.0, kd: 5.0 });
        let vehicle = Vehicle::new(p).unwrap();
        let motor = common::standin_motor();
        for settings in every_setting() {
            let trace = simulate(&vehicle, &motor, &cycle, &settings).unwrap();
            assert_agree(&Summary::of(&trace), &recount(&trace, &vehicle), &vehicle, &format!("{settings:?}"));
        }
    }
}
