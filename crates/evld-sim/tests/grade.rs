//! Road grade: the road load adds m·g·sin θ, the books carry it as m·g·Δh, a closed loop
//! books to 0, a climb costs at least its potential energy, and a level grade changes
//! nothing.

mod common;

use evld_sim::{DriveCycle, DriverModel, EnergyBreakdown, FeedForward, Mode, SimSettings, Summary, simulate};

const G_MPS2: f64 = 9.806_65;

fn settings() -> SimSettings {
    SimSettings {
        driver: DriverModel::Force,
        mode: Mode::Physics,
        feed_forward: FeedForward::RoadLoadAndInertia,
    }
}

/// A cruise at `speed_mps` for `n` seconds at 1 Hz.
fn cruise(speed_mps: f64, n: usize) -> DriveCycle {
    let t = (0..n).map(|k| k as f64).collect();
    DriveCycle::new("cruise", t, vec![speed_mps; n]).unwrap()
}

/// m·g·Σ sin θ_k·v̄_k·Δt_k of a trace, from the cycle's grades and the vehicle's mass alone.
fn climb_work_j(mass_kg: f64, grade: &[f64], trace: &evld_sim::SimTrace) -> f64 {
    trace
        .steps()
        .zip(trace.step_durations_s())
        .zip(grade)
        .map(|((r, dt), g)| mass_kg * G_MPS2 * (g / (1.0 + g * g).sqrt()) * r.step_mean_speed_mps * dt)
        .sum()
}

#[test]
fn the_books_carry_the_grade_as_m_g_delta_h_and_a_closed_loop_books_zero() {
    let vehicle = common::car(1500.0, 9.0, 2.2);
    let motor = common::ct_cp_motor(300.0, 120e3, 12_000.0);
    let n = 601;
    // Up 4 % for 300 s, down 4 % for 300 s at a steady 20 m/s: the car ends where it began.
    let grade: Vec<f64> = (0..n).map(|k| if k < 300 { 0.04 } else { -0.04 }).collect();
    let cycle = cruise(20.0, n).with_grade_frac(grade.clone()).unwrap();
    let trace = simulate(&vehicle, &motor, &cycle, &settings()).unwrap();
    let e = EnergyBreakdown::of(&trace);
    let expected_j = climb_work_j(vehicle.mass_kg(), &grade, &trace);
    assert!(
        (e.grade_j - expected_j).abs() <= 1e-9 * expected_j.abs().max(1.0),
        "{} against {expected_j}",
        e.grade_j
    );
    let half_climb_j = vehicle.mass_kg() * G_MPS2 * 0.04 / 1.0008_f64.sqrt() * 20.0 * 300.0;
    assert!(
        e.grade_j.abs() <= 1e-6 * half_climb_j,
        "closed loop booked {} J (half climb {half_climb_j} J)",
        e.grade_j
    );
    // The car followed the trace: the grade is in the driver's feed-forward.
    assert!(Summary::of(&trace).rms_error_unlimited_mps < 1e-3);
    assert_eq!(Summary::of(&trace).grade_energy_j.to_bits(), e.grade_j.to_bits());
}

#[test]
fn a_climb_costs_at_least_its_potential_energy_and_a_level_grade_changes_nothing() {
    let vehicle = common::car(1500.0, 9.0, 2.2);
    let motor = common::ct_cp_motor(300.0, 120e3, 12_000.0);
    let level = cruise(15.0, 301);
    let climb = cruise(15.0, 301).with_grade_frac(vec![0.03; 301]).unwrap();
    let s_level = Summary::of(&simulate(&vehicle, &motor, &level, &settings()).unwrap());
    let s_climb = Summary::of(&simulate(&vehicle, &motor, &climb, &settings()).unwrap());
    let potential_j = vehicle.mass_kg() * G_MPS2 * (0.03 / 1.0009_f64.sqrt()) * 15.0 * 300.0;
    assert!((s_climb.grade_energy_j - potential_j).abs() <= 1e-3 * potential_j, "{}", s_climb.grade_energy_j);
    let extra_j = s_climb.battery_energy_j - s_level.battery_energy_j;
    assert!(extra_j > potential_j && extra_j < 1.3 * potential_j, "extra {extra_j} J for {potential_j} J");
    assert_eq!(s_level.grade_energy_j.to_bits(), 0.0_f64.to_bits());
    // A grade of 0 everywhere is the level road, to the bit.
    let zero = cruise(15.0, 301).with_grade_frac(vec![0.0; 301]).unwrap();
    assert!(zero.grade_frac().is_none());
    assert_eq!(Summary::of(&simulate(&vehicle, &motor, &zero, &settings()).unwrap()), s_level);
}

#[test]
fn a_descent_regenerates_and_every_bundled_cycle_closes_its_books_on_a_grade() {
    let vehicle = common::car(1500.0, 9.0, 2.2);
    let motor = common::ct_cp_motor(300.0, 120e3, 12_000.0);
    let descent = cruise(15.0, 301).with_grade_frac(vec![-0.06; 301]).unwrap();
    let s = Summary::of(&simulate(&vehicle, &motor, &descent, &settings()).unwrap());
    assert!(s.battery_energy_j < 0.0 && s.grade_energy_j < 0.0, "{s:?}");
    for name in common::CYCLES {
        let cycle = common::cycle(name);
        let grade = (0..cycle.len()).map(|k| 0.05 * (k as f64 / 60.0).sin()).collect();
        // simulate checks that the wheel work is ΔKE plus the road load's work, grade and all.
        let trace = simulate(&vehicle, &motor, &cycle.with_grade_frac(grade).unwrap(), &settings());
        assert!(trace.is_ok(), "{name}: {:?}", trace.err());
    }
}

#[test]
fn grades_are_refused_when_not_finite_or_steeper_than_100_pct() {
    for bad in [f64::NAN, 1.5, -1.01] {
        let e = cruise(10.0, 3).with_grade_frac(vec![0.0, bad, 0.0]).unwrap_err().to_string();
        assert!(e.contains("sample 1") && e.contains("grade"), "{e}");
    }
    let e = cruise(10.0, 3).with_grade_frac(vec![0.0; 2]).unwrap_err().to_string();
    assert!(e.contains("road grade: 2 samples, one per cycle sample is needed (the cycle has 3)"), "{e}");
}
