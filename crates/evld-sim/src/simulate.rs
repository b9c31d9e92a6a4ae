//! The thesis's EV Model 1 (pedal) and EV Model 2 (force) over a drive cycle: at every
//! sample the step ([`crate::step`]), then its motor and battery state, state of charge,
//! limit lines and energy books.

use crate::battery::StateOfCharge;
use crate::cycle::DriveCycle;
use crate::driver::{acceleration_per_command, check_loop_stability};
use crate::envelope::LimitLines;
use crate::error::SimError;
use crate::motor::Motor;
use crate::powertrain::Powertrain;
use crate::settings::{Choices, DriverModel, Mode, PhysicsChoices, SimSettings, ThesisChoices};
use crate::step::{DriveState, SampleTimes, Step, sample};
use crate::trace::{SimTrace, StepRecord};
use crate::vehicle::Vehicle;

/// Simulate `vehicle` with `motor` following `cycle`.
///
/// Per sample k (time t_k, reference v_ref,k, actual v_k):
/// e = v_ref − v; the PID gives u; ω = v·τ; T_full = envelope(ω);
/// Model 1: F = (u/100)·F_ach + FF, Model 2: F = u + FF, with FF = C_0 + C_1·v + C_2·v²
/// (plus m_tot·Δv_ref/Δt with [`crate::FeedForward::RoadLoadAndInertia`]);
/// F is saturated to the achievable force and the step flagged; T follows from F through
/// the transmission; v_{k+1} = max(0, v_k + (F − F_res(v_k))/m_tot·(t_{k+1} − t_k)), a
/// speed at or below [`crate::STANDSTILL_SPEED_MPS`] counting as 0 in physics mode.
/// Then the loss model, efficiency, battery power and state of charge at every sample; the
/// run's summary is [`crate::Summary::of`] the trace.
///
/// # Errors
/// [`SimError::EnvelopeTooShort`] when the motor cannot reach the shaft speed of the
/// cycle's top speed; [`SimError::UnstableDriver`] when the driver's loop is unstable at one
/// of the cycle's steps ([`crate::check_loop_stability`]).
pub fn simulate(
    vehicle: &Vehicle,
    motor: &Motor,
    cycle: &DriveCycle,
    settings: &SimSettings,
) -> Result<SimTrace, SimError> {
    match settings.mode {
        Mode::Physics => simulate_in::<PhysicsChoices>(vehicle, motor, cycle, *settings),
        Mode::Thesis => simulate_in::<ThesisChoices>(vehicle, motor, cycle, *settings),
    }
}

/// [`simulate`] compiled for the mode whose choices are `C`.
fn simulate_in<C: Choices>(
    vehicle: &Vehicle,
    motor: &Motor,
    cycle: &DriveCycle,
    settings: SimSettings,
) -> Result<SimTrace, SimError> {
    let tau = vehicle.tau_per_m();
    let envelope = &motor.envelope;
    let cycle_max_radps = cycle.max_speed_mps() * tau;
    if cycle_max_radps > envelope.max_speed_radps() {
        return Err(SimError::EnvelopeTooShort {
            envelope_max_radps: envelope.max_speed_radps(),
            cycle_max_radps,
            cycle_max_speed_mps: cycle.max_speed_mps(),
            tau_per_m: tau,
        });
    }
    let road = vehicle.road_load();
    let (lowest_n, at_mps) = road.lowest_over(cycle.max_speed_mps());
    if lowest_n < 0.0 {
        return Err(SimError::NegativeRoadLoad {
            c0_n: road.c0_n,
            c1_n_per_mps: road.c1_n_per_mps,
            c2_n_per_mps2: road.c2_n_per_mps2,
            force_n: lowest_n,
            speed_kmh: crate::units::mps_to_kmh(at_mps),
            max_speed_kmh: crate::units::mps_to_kmh(cycle.max_speed_mps()),
        });
    }
    let pt = Powertrain::<C>::new(vehicle, motor, settings);
    check_driver(vehicle, motor, cycle, settings, &pt)?;
    let (time, reference) = (cycle.time_s(), cycle.speed_mps());
    let n = time.len().min(reference.len());
    let mut records = Vec::with_capacity(n);
    let mut state = DriveState::new(&pt, reference.first().copied().unwrap_or(0.0));
    let mut soc = StateOfCharge::new(pt.battery.initial_soc_frac);
    let mut limit_segment = 0;
    let mut evaluated = 0;
    let mut step = None;
    let grade = cycle.grade_frac();
    for k in 0..n {
        let x = SampleTimes {
            time_s: time[k],
            reference_mps: reference[k],
            next_reference_mps: reference.get(k + 1).copied(),
            step: Step::around(time, k, step),
            grade_force_n: grade.map_or(0.0, |g| pt.grade_force_n(g[k])),
        };
        step = Some(x.step);
        let (record, next_speed_mps) = sample(&pt, &mut state, x);
        state.speed_mps = next_speed_mps;
        records.push(record);
        if records.len() - evaluated == MOTOR_BLOCK || k + 1 == n {
            for (j, r) in records[evaluated..].iter_mut().enumerate() {
                let k = evaluated + j;
                pt.motor_at(r);
                pt.battery_at(r);
                let dt_s = if k + 1 < n { time[k + 1] - time[k] } else { 0.0 };
                r.soc_frac = soc.next(r.battery_current_a * dt_s * pt.inverse_charge_per_as);
                if !pt.choices().limit_lines_from_cycle {
                    let torque_nm = pt.envelope_torque_nm(r.shaft_speed_radps, &mut limit_segment);
                    r.torque_limit_line_nm = torque_nm;
                    r.power_limit_line_w = torque_nm * r.shaft_speed_radps.max(0.0);
                }
            }
            evaluated = records.len();
        }
    }
    if pt.choices().limit_lines_from_cycle {
        set_limit_lines_from_cycle(&mut records);
    }
    if pt.choices().motor_at_step_mean {
        EnergyBooks::of(&records).check(&pt, &records)?;
    }
    Ok(SimTrace::new(settings, *vehicle.battery(), *vehicle.equipment(), records))
}

/// Samples whose motor is evaluated together, after their dynamics (the motor and battery
/// state feed nothing back into the driver or the vehicle). Measured with
/// `tools/ab_bench.sh 3 wltc3b` (interleaved runs, medians, 2-core EPYC, 2026-12-21): a block
/// evaluated record by record took 76.6 µs a WLTC 3b run (Model 1), stage by stage (every
/// motor, then every battery) 84.0 µs, so the stages were dropped; sample by sample, inside
/// the dynamics' loop, one criterion run took 104 µs against the block's 73.5 µs.
const MOTOR_BLOCK: usize = 64;

/// The wheel work Σ F·v̄·Δt and the road-load work Σ F_res·v̄·Δt of a run, summed sample by
/// sample, and the scale of the work done (Σ of their magnitudes).
#[derive(Debug, Clone, Copy, Default)]
#[allow(clippy::struct_field_names, reason = "the suffix is the unit")]
struct EnergyBooks {
    wheel_work_j: f64,
    road_load_work_j: f64,
    work_scale_j: f64,
}

impl EnergyBooks {
    /// The books of a run's records, through the run's one integrator.
    fn of(records: &[StepRecord]) -> Self {
        let [wheel_work_j, road_load_work_j, work_scale_j] = crate::trace::integrals(records, |r| {
            let (wheel_w, road_w) =
                (r.applied_force_n * r.step_mean_speed_mps, r.road_load_n * r.step_mean_speed_mps);
            [wheel_w, road_w, wheel_w.abs() + road_w.abs()]
        });
        Self { wheel_work_j, road_load_work_j, work_scale_j }
    }

    /// Physics: the wheel work is the change of kinetic energy plus the road-load work (to
    /// rounding, 1e-9 of the work done); anything else is a bug.
    fn check<C: Choices>(&self, pt: &Powertrain<C>, records: &[StepRecord]) -> Result<(), SimError> {
        let (first, last) = match (records.first(), records.last()) {
            (Some(first), Some(last)) => (first.speed_mps, last.speed_mps),
            _ => return Ok(()),
        };
        let kinetic_energy_j = 0.5 * pt.mass_kg * (last * last - first * first);
        let imbalance_j = self.wheel_work_j - kinetic_energy_j - self.road_load_work_j;
        // NaN fails the comparison too.
        if imbalance_j.abs() <= 1e-9 * self.work_scale_j.max(1.0) {
            Ok(())
        } else {
            Err(SimError::EnergyBalance {
                wheel_work_j: self.wheel_work_j,
                kinetic_energy_j,
                road_load_work_j: self.road_load_work_j,
            })
        }
    }
}

/// The driver's loop must be stable at every step of the cycle, with the car's largest
/// acceleration per command (Model 1 brakes with τ/η where it drives with τ·η).
fn check_driver<C: Choices>(
    vehicle: &Vehicle,
    motor: &Motor,
    cycle: &DriveCycle,
    settings: SimSettings,
    pt: &Powertrain<C>,
) -> Result<(), SimError> {
    let mut g = acceleration_per_command(vehicle, motor.envelope.peak_torque_nm(), settings.driver);
    if settings.driver == DriverModel::Pedal {
        g *= pt.braking_per_traction.max(1.0);
    }
    // The cycle's distinct steps: a run of equal steps (most cycles are one) counts once
    // before the sort.
    let same = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs();
    let mut steps: Vec<f64> = Vec::new();
    for dt_s in cycle.time_s().windows(2).map(|t| t[1] - t[0]) {
        if !steps.last().is_some_and(|&last| same(dt_s, last)) {
            steps.push(dt_s);
        }
    }
    steps.sort_by(f64::total_cmp);
    steps.dedup_by(|a, b| same(*a, *b));
    check_loop_stability(&pt.gains, g, steps, settings.driver).map_err(|e| match e {
        // Say where the cycle takes that step: a gap in a file is found by its samples.
        SimError::UnstableDriver { model, dt_s, kp_per_s, ki_per_s2, kd, .. } => {
            let t = cycle.time_s();
            let k = t.windows(2).position(|w| same(w[1] - w[0], dt_s)).unwrap_or(0);
            let place = format!(
                " (first between the cycle's samples {} and {}, counting from 1: t = {} s → {} s{})",
                k + 1,
                k + 2,
                t[k],
                t[k + 1],
                if dt_s > 10.0 { ": a gap in the cycle? sample it at most a few seconds apart" } else { "" }
            );
            SimError::UnstableDriver { model, dt_s, place, kp_per_s, ki_per_s2, kd }
        }
        other => other,
    })
}

/// The limit lines the thesis draws, from the cycle's maxima: T_max = max T, P_max = max
/// P_mech, constant torque up to P_max/T_max, constant power above, with both lines zero at
/// the top-speed sample (the first, if several). (Otherwise each record's lines are the
/// envelope itself at its shaft speed: torque T_env(ω), power T_env(ω)·ω, zero beyond the top
/// speed, set as the run goes.)
fn set_limit_lines_from_cycle(records: &mut [StepRecord]) {
    let raise = |m: f64, x: f64| if x > m { x } else { m };
    let lines = LimitLines {
        torque_nm: records.iter().fold(0.0, |m, r| raise(m, r.torque_nm)),
        power_w: records.iter().fold(0.0, |m, r| raise(m, r.mechanical_power_w)),
        max_speed_radps: f64::INFINITY,
    };
    let mut top = (f64::NEG_INFINITY, 0);
    for (k, r) in records.iter().enumerate() {
        if r.shaft_speed_radps > top.0 {
            top = (r.shaft_speed_radps, k);
        }
    }
    for (k, r) in records.iter_mut().enumerate() {
        (r.torque_limit_line_nm, r.power_limit_line_w) =
            if k == top.1 { (0.0, 0.0) } else { lines.at(r.shaft_speed_radps) };
    }
}

/// Coast down from `initial_speed_mps` with no traction, by the same explicit integration
/// as [`simulate`]: returns the speed at every multiple of `dt_s` up to `duration_s` [m/s].
pub fn coast_down(vehicle: &Vehicle, initial_speed_mps: f64, dt_s: f64, duration_s: f64) -> Vec<f64> {
    let road = vehicle.road_load();
    let inverse_mass_per_kg = 1.0 / vehicle.equivalent_mass_kg();
    let steps = (duration_s / dt_s).round() as usize;
    let mut speed_mps = initial_speed_mps;
    let mut out = Vec::with_capacity(steps + 1);
    out.push(speed_mps);
    for _ in 0..steps {
        let road_load_n = road.force_n(speed_mps);
        speed_mps =
            crate::powertrain::newton_speed_mps(speed_mps, 0.0, road_load_n, inverse_mass_per_kg, dt_s)
                .max(0.0);
        out.push(speed_mps);
    }
    out
}

// The integration tests' bundled-data fixtures.
#[cfg(test)]
#[path = "../tests/common.rs"]
mod common;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::exact::is_zero;
    use crate::settings::{DriverModel, FeedForward, Mode};
    use crate::vehicle::thesis_city_car;

    /// The stand-in motor, the thesis car and four bundled cycles.
    fn fixtures() -> (Motor, Vehicle, Vec<DriveCycle>) {
        let vehicle = Vehicle::new(thesis_city_car()).unwrap();
        let cycles = ["wltc_class3b", "udds", "us06", "nedc"].into_iter().map(common::cycle).collect();
        (common::standin_motor(), vehicle, cycles)
    }

    /// Books that do not close are an error, never a result: one record's force changed
    /// after the run breaks them.
    #[test]
    fn broken_energy_books_are_an_error() {
        let (motor, vehicle, cycles) = fixtures();
        let settings = SimSettings::default();
        let trace = simulate(&vehicle, &motor, &cycles[0], &settings).unwrap();
        let pt = Powertrain::<PhysicsChoices>::new(&vehicle, &motor, settings);
        let mut records = trace.records().to_vec();
        assert!(EnergyBooks::of(&records).check(&pt, &records).is_ok());
        records[300].applied_force_n += 50.0;
        let e = EnergyBooks::of(&records).check(&pt, &records).unwrap_err();
        assert!(
            matches!(e, SimError::EnergyBalance { .. }) && e.to_string().contains("internal error"),
            "{e}"
        );
    }

    /// Physics: the limit lines are the envelope itself — a rising, wobbling envelope too —
    /// torque T_env(ω) and power T_env(ω)·ω at every record's shaft speed.
    #[test]
    fn the_limit_lines_follow_the_envelope() {
        let (_, vehicle, cycles) = fixtures();
        let rpm = crate::units::RADPS_PER_RPM;
        let envelope = crate::envelope::MotorEnvelope::new(
            [0.0, 750.0, 3000.0, 3100.0, 6000.0, 12_000.0].iter().map(|n| n * rpm).collect(),
            vec![70.0, 82.0, 80.0, 80.5, 40.0, 19.0],
        )
        .unwrap();
        let motor = Motor { envelope: envelope.clone(), losses: crate::losses::LossModel::THESIS.into() };
        let trace = simulate(&vehicle, &motor, &cycles[0], &SimSettings::default()).unwrap();
        for r in trace.steps() {
            let t = envelope.torque_at(r.shaft_speed_radps, crate::envelope::Interpolation::Linear);
            assert_eq!(r.torque_limit_line_nm.to_bits(), t.to_bits(), "{}", r.shaft_speed_radps);
            assert!(
                (r.power_limit_line_w - t * r.shaft_speed_radps).abs()
                    <= 1e-9 * r.power_limit_line_w.max(1.0)
            );
        }
    }

    /// The driver's record adds up: the command is P + I + D exactly (before Model 1's pedal
    /// clamp), and Model 2's demanded force is P + I + D + the feed-forward exactly, on every
    /// bundled cycle, both feed-forwards, both modes.
    #[test]
    fn the_pid_terms_and_the_feed_forward_add_up_to_the_command() {
        let (motor, vehicle, cycles) = fixtures();
        for cycle in &cycles {
            for feed_forward in [FeedForward::RoadLoad, FeedForward::RoadLoadAndInertia] {
                for mode in [Mode::Physics, Mode::Thesis] {
                    for driver in [DriverModel::Pedal, DriverModel::Force] {
                        let settings = SimSettings { driver, mode, feed_forward };
                        let trace = simulate(&vehicle, &motor, cycle, &settings).unwrap();
                        let mut driven = 0;
                        for r in trace.steps() {
                            let pid = r.proportional + r.integral + r.derivative;
                            let held = is_zero(r.command) && is_zero(pid) && is_zero(r.demanded_force_n);
                            if held {
                                continue;
                            }
                            driven += 1;
                            let context = format!("{driver:?} {mode:?} {feed_forward:?} at {} s", r.time_s);
                            match driver {
                                DriverModel::Force => {
                                    assert_eq!(r.command.to_bits(), pid.to_bits(), "{context}");
                                    let total = pid + r.feed_forward_n;
                                    assert_eq!(total.to_bits(), r.demanded_force_n.to_bits(), "{context}");
                                }
                                DriverModel::Pedal if pid.abs() <= 100.0 => {
                                    assert_eq!(r.command.to_bits(), pid.to_bits(), "{context}");
                                }
                                DriverModel::Pedal => {
                                    assert_eq!(
                                        r.command.to_bits(),
                                        pid.clamp(-100.0, 100.0).to_bits(),
                                        "{context}"
                                    );
                                }
                            }
                        }
                        assert!(driven > trace.len() / 2, "{driver:?} {mode:?}: {driven} driven samples");
                    }
                }
            }
        }
    }
}
