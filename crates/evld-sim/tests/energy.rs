//! The energy books of a run close: with each step's mean speed v̄ (distance/Δt), the wheel
//! work Σ F·v̄·Δt is the change of kinetic energy plus the road-load work Σ F_res·v̄·Δt, to
//! 1e-9, on every bundled cycle, both models, both feed-forwards and several vehicles; no
//! run gains energy over a rest-to-rest cycle; and the step size barely changes the answer.

mod common;

use evld_sim::{
    DriveCycle, DriverModel, EnergyBreakdown, FeedForward, Mode, SimSettings, SimTrace, Summary, Vehicle,
    simulate,
};

/// (wheel work, change of kinetic energy, road-load work) of a trace [J].
fn books(vehicle: &Vehicle, trace: &SimTrace) -> (f64, f64, f64) {
    let (mut wheel, mut road) = (0.0, 0.0);
    for (r, dt) in trace.steps().zip(trace.step_durations_s()) {
        wheel += r.applied_force_n * r.step_mean_speed_mps * dt;
        road += r.road_load_n * r.step_mean_speed_mps * dt;
    }
    let r = trace.records();
    let (v0, v1) = (r[0].speed_mps, r[r.len() - 1].speed_mps);
    (wheel, 0.5 * vehicle.equivalent_mass_kg() * (v1 * v1 - v0 * v0), road)
}

fn settings(driver: DriverModel, feed_forward: FeedForward) -> SimSettings {
    SimSettings { driver, mode: Mode::Physics, feed_forward }
}

#[test]
fn wheel_work_is_kinetic_energy_plus_road_load_work_on_every_cycle_and_vehicle() {
    for (name, vehicle, motor) in common::vehicles_and_motors() {
        for cycle_name in common::CYCLES {
            let cycle = common::cycle(cycle_name);
            for driver in [DriverModel::Pedal, DriverModel::Force] {
                for feed_forward in [FeedForward::RoadLoad, FeedForward::RoadLoadAndInertia] {
                    let trace = simulate(&vehicle, &motor, &cycle, &settings(driver, feed_forward)).unwrap();
                    let (wheel, kinetic, road) = books(&vehicle, &trace);
                    let context = format!("{name}, {cycle_name}, {driver:?}, {feed_forward:?}");
                    assert!(
                        (wheel - kinetic - road).abs() <= 1e-9 * road,
                        "{context}: wheel {wheel} J against ΔKE {kinetic} J + road {road} J"
                    );
                    // The mechanical energy at the shaft covers the wheel work through the
                    // transmission, and the battery covers the shaft plus the losses.
                    let s = Summary::of(&trace);
                    assert!(s.battery_energy_j > 0.0, "{context}: battery energy {} J", s.battery_energy_j);
                    let shaft: f64 = trace
                        .steps()
                        .zip(trace.step_durations_s())
                        .map(|(r, dt)| r.mechanical_power_w * dt)
                        .sum();
                    assert!(shaft > 0.0 && shaft < s.battery_energy_j, "{context}: shaft {shaft} J");
                    // The report's energy breakdown is the same books.
                    let e = EnergyBreakdown::of(&trace);
                    let scale = e.battery_drawn_j;
                    assert!(
                        (e.battery_net_j() - s.battery_energy_j).abs() <= 1e-9 * scale,
                        "{context}: {e:?}"
                    );
                    assert!((e.shaft_work_j - shaft).abs() <= 1e-9 * scale, "{context}: {e:?}");
                    assert!(
                        (e.wheel_traction_j - e.wheel_braking_j - wheel).abs() <= 1e-9 * scale,
                        "{context}"
                    );
                    // Each direction's books: the shaft's two directions make its net, the
                    // losses of both make the total, the transmission takes its share of each
                    // (η_t while driving, 1/η_t while braking: a loss, never a gain), and the
                    // cycle's efficiencies lie between those of its steps.
                    assert!(
                        (e.motoring_shaft_j - e.generating_shaft_j - e.shaft_work_j).abs() <= 1e-9 * scale,
                        "{context}: {e:?}"
                    );
                    assert!(
                        (e.motoring_loss_j + e.generating_loss_j + e.idle_loss_j - e.loss_j()).abs()
                            <= 1e-9 * scale,
                        "{context}: {e:?}"
                    );
                    assert!(e.transmission_loss_j() >= -1e-9 * scale, "{context}: {e:?}");
                    let eta_t = vehicle.params().transmission_efficiency_frac;
                    assert!(
                        e.transmission_loss_j()
                            <= (1.0 - eta_t) * (e.motoring_shaft_j + e.wheel_braking_j) + 1e-9 * scale,
                        "{context}: {e:?}"
                    );
                    let (lo, hi) = trace
                        .steps()
                        .filter(|r| r.mechanical_power_w > 0.0)
                        .filter_map(|r| r.efficiency_frac)
                        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(x), b.max(x)));
                    let eta = e.motoring_efficiency_frac().unwrap();
                    assert!(eta >= lo - 1e-12 && eta <= hi + 1e-12, "{context}: {eta} outside {lo}..{hi}");
                    assert!(
                        (e.battery_net_j() - e.shaft_work_j - e.loss_j()).abs() <= 1e-9 * scale,
                        "{context}: battery {} J against shaft {} J + losses {} J",
                        e.battery_net_j(),
                        e.shaft_work_j,
                        e.loss_j()
                    );
                }
            }
        }
    }
}

/// A cycle resampled linearly at `hz` samples a second.
fn resampled(cycle: &DriveCycle, hz: u32) -> DriveCycle {
    let (t, v) = (cycle.time_s(), cycle.speed_mps());
    let n = ((t[t.len() - 1] - t[0]) * f64::from(hz)).round() as usize;
    let (mut time, mut speed) = (Vec::with_capacity(n + 1), Vec::with_capacity(n + 1));
    let mut j = 0;
    for i in 0..=n {
        let x = t[0] + i as f64 / f64::from(hz);
        while j + 2 < t.len() && t[j + 1] <= x {
            j += 1;
        }
        let a = ((x - t[j]) / (t[j + 1] - t[j])).clamp(0.0, 1.0);
        time.push(x);
        speed.push(v[j] + a * (v[j + 1] - v[j]));
    }
    DriveCycle::new(format!("{} at {hz} Hz", cycle.name()), time, speed).unwrap()
}

/// Consumption [Wh/km] of the thesis car with the stand-in on WLTC 3b at 1, 10 and 100 Hz
/// (printed with --nocapture for the README): 1 Hz and 10 Hz agree within 1 %.
#[test]
fn the_step_size_barely_changes_the_consumption() {
    let (_, vehicle, motor) = common::vehicles_and_motors().swap_remove(0);
    let cycle = common::cycle("wltc_class3b");
    for driver in [DriverModel::Pedal, DriverModel::Force] {
        let consumption = |c: &DriveCycle| {
            let trace = simulate(&vehicle, &motor, c, &settings(driver, FeedForward::RoadLoad)).unwrap();
            Summary::of(&trace).consumption_j_per_m / 3.6
        };
        let at_1 = consumption(&cycle);
        let at_10 = consumption(&resampled(&cycle, 10));
        let at_100 = consumption(&resampled(&cycle, 100));
        println!("{driver:?}: {at_1:.2} Wh/km at 1 Hz, {at_10:.2} at 10 Hz, {at_100:.2} at 100 Hz");
        assert!((at_10 - at_1).abs() <= 0.01 * at_10, "{driver:?}: {at_1} against {at_10} Wh/km");
    }
}

/// A traction-limited step's torque is the envelope's at the step's mean shaft speed τ·v̄ (the
/// limit iterated to the mean speed), not at its start speed, which in the constant-power
/// region would exceed the envelope at v̄ by up to 8 % on these cycles.
#[test]
fn a_limited_step_gives_the_envelope_torque_at_its_mean_speed() {
    let (_, vehicle, motor) = common::vehicles_and_motors().swap_remove(0);
    let mut worst: f64 = 0.0;
    for cycle_name in common::CYCLES {
        let trace = simulate(&vehicle, &motor, &common::cycle(cycle_name), &SimSettings::default()).unwrap();
        for r in trace.steps().filter(|r| r.limit == evld_sim::Limit::Traction) {
            let allowed = motor.envelope.torque_at(r.shaft_speed_radps, evld_sim::Interpolation::Linear);
            if allowed > 0.0 {
                worst = worst.max((r.torque_nm / allowed - 1.0).abs());
            }
        }
    }
    assert!(worst < 1e-9, "{worst}");
}
