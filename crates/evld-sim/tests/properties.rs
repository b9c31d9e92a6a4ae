//! Property: battery energy = motor power + losses, and wheel work = ΔE_kin + road-load work
//! (to 1e-9 in physics mode, stops included), on any valid cycle and vehicle.

mod common;

use evld_sim::{
    DriveCycle, DriverModel, FeedForward, Mode, SimError, SimSettings, Vehicle, simulate, thesis_city_car,
};
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn energy_balance_holds_for_any_valid_cycle_and_vehicle(
        steps in prop::collection::vec((0.05..1.0_f64, -1.5..1.5_f64), 2..300),
        mass in 800.0..3000.0_f64,
        c0 in 0.0..400.0_f64,
        c2 in 0.0..1.5_f64,
        eta in 0.7..1.0_f64,
        force_model in any::<bool>(),
        thesis in any::<bool>(),
        inertia in any::<bool>(),
    ) {
        let mut t = 0.0;
        let (mut time, mut speed) = (vec![0.0], vec![0.0]);
        // A drivable reference: bounded accelerations, speeds kept within 2..30 m/s after the start.
        let (mut v, mut floor): (f64, f64) = (0.0, 0.0);
        for (dt, a) in steps {
            t += dt;
            // Accelerate away from standstill first, then wander between 2 and 30 m/s.
            let a = if floor > 0.0 { a } else { a.abs() };
            v = (v + a * dt).clamp(floor, 30.0);
            if v > 2.0 {
                floor = 2.0;
            }
            time.push(t);
            speed.push(v);
        }
        let cycle = DriveCycle::new("random", time, speed).unwrap();
        let mut p = thesis_city_car();
        p.mass_kg = mass;
        p.road_load.c0_n = c0;
        p.road_load.c2_n_per_mps2 = c2;
        p.transmission_efficiency_frac = eta;
        let vehicle = Vehicle::new(p).unwrap();
        let motor = common::standin_motor();
        let settings = SimSettings {
            driver: if force_model { DriverModel::Force } else { DriverModel::Pedal },
            mode: if thesis { Mode::Thesis } else { Mode::Physics },
            feed_forward: if inertia { FeedForward::RoadLoadAndInertia } else { FeedForward::RoadLoad },
        };
        // evld's default driver keeps the thesis's loop on any car: stable at these steps.
        // The printed program's fixed gains are not, on a light car: such a run is refused.
        let trace = match simulate(&vehicle, &motor, &cycle, &settings) {
            Err(SimError::UnstableDriver { .. }) if thesis => return Ok(()),
            other => other.unwrap(),
        };
        let steps: Vec<_> = trace.steps().collect();
        let (mut battery, mut motor_side, mut wheel, mut road, mut clamped) = (0.0, 0.0, 0.0, 0.0, false);
        for (w, dt) in steps.windows(2).zip(trace.step_durations_s()) {
            let (r, next) = (&w[0], &w[1]);
            battery += r.battery_power_w * dt;
            motor_side += (r.mechanical_power_w + r.losses.total_w) * dt;
            // Physics: each step's mean speed (distance/Δt, exact in a step that ends in a
            // stop); the thesis evaluates at the sample and clamps.
            let mean = if thesis { 0.5 * (r.speed_mps + next.speed_mps) } else { r.step_mean_speed_mps };
            wheel += r.applied_force_n * mean * dt;
            road += r.road_load_n * mean * dt;
            // The v ≥ 0 clamp (and the thesis's 38 m/s clamp) discards energy by design.
            let predicted = r.speed_mps + (r.applied_force_n - r.road_load_n) / vehicle.equivalent_mass_kg() * dt;
            clamped |= (predicted - next.speed_mps).abs() > 1e-9;
        }
        prop_assert!((battery - motor_side).abs() <= 1e-9 * battery.abs().max(motor_side.abs()).max(1.0));
        prop_assert!(!clamped || thesis || steps.iter().any(|r| r.speed_mps <= 0.0), "clamped without reason");
        if !thesis {
            // Physics: the books close to 1e-9 in every run, stops included.
            let m = vehicle.equivalent_mass_kg();
            let (v0, v1) = (steps[0].speed_mps, steps[steps.len() - 1].speed_mps);
            let kinetic = 0.5 * m * (v1 * v1 - v0 * v0);
            let scale = road.abs().max(kinetic.abs()).max(1.0);
            prop_assert!((wheel - kinetic - road).abs() <= 1e-9 * scale, "wheel {wheel}, kinetic {kinetic}, road {road}");
        } else if !clamped {
            let m = vehicle.equivalent_mass_kg();
            let (v0, v1) = (steps[0].speed_mps, steps[steps.len() - 1].speed_mps);
            let kinetic = 0.5 * m * (v1 * v1 - v0 * v0);
            let scale = wheel.abs().max(road.abs()).max(kinetic.abs()).max(1.0);
            prop_assert!((wheel - kinetic - road).abs() <= 1e-6 * scale, "wheel {wheel}, kinetic {kinetic}, road {road}");
        }
    }
}
