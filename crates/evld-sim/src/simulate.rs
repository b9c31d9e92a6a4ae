//! The thesis's EV Model 1 (pedal) and EV Model 2 (force) over a drive cycle: the sample
//! step ([`crate::step`]) at every sample and, a block of samples at a time, their motor and
//! battery state, state of charge, limit lines and energy books.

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
/// speed at or below [`crate::STANDSTILL_SPEED_MPS`] counting as 0 in physics mode (in the
/// usual physics sample the same update is evaluated re-associated: equal up to rounding).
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
    simulate_with(vehicle, motor, cycle, *settings, false)
}

/// [`simulate`], compiled for the mode's choices; with every sample through the
/// step-for-step arithmetic when `step_for_step` (for the test that compares it with the
/// re-associated usual sample).
fn simulate_with(
    vehicle: &Vehicle,
    motor: &Motor,
    cycle: &DriveCycle,
    settings: SimSettings,
    step_for_step: bool,
) -> Result<SimTrace, SimError> {
    match settings.mode {
        Mode::Physics => simulate_in::<PhysicsChoices>(vehicle, motor, cycle, settings, step_for_step),
        Mode::Thesis => simulate_in::<ThesisChoices>(vehicle, motor, cycle, settings, step_for_step),
    }
}

/// [`simulate_with`] in the mode whose choices are `C`.
fn simulate_in<C: Choices>(
    vehicle: &Vehicle,
    motor: &Motor,
    cycle: &DriveCycle,
    settings: SimSettings,
    step_for_step: bool,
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
    let pt = Powertrain::<C>::new(vehicle, motor, settings);
    check_driver(vehicle, motor, cycle, settings, &pt)?;
    let (time, reference) = (cycle.time_s(), cycle.speed_mps());
    let n = time.len().min(reference.len());
    let mut records = Vec::with_capacity(n);
    let mut state = DriveState::new(&pt, reference.first().copied().unwrap_or(0.0));
    let mut motor_pass = MotorPass::new(&pt);
    let mut evaluated = 0;
    let mut step = None;
    for k in 0..n {
        let x = SampleTimes {
            time_s: time[k],
            reference_mps: reference[k],
            next_reference_mps: reference.get(k + 1).copied(),
            step: Step::around(&pt, time, k, step),
        };
        step = Some(x.step);
        let (record, next_speed_mps) = sample(&pt, &mut state, x, step_for_step);
        records.push(record);
        state.speed_mps = next_speed_mps;
        if records.len() - evaluated == MOTOR_BLOCK || k + 1 == n {
            motor_pass.evaluate(&pt, &mut records[evaluated..], &time[evaluated..], n - evaluated);
            evaluated = records.len();
        }
    }
    if pt.choices().limit_lines_from_cycle {
        set_limit_lines_from_cycle(&mut records);
    }
    if pt.choices().motor_at_step_mean {
        motor_pass.books.check(&pt, &records)?;
    }
    Ok(SimTrace::new(settings, *vehicle.battery(), records))
}

/// Samples whose motor is evaluated together, after their dynamics: the motor and battery
/// state feed nothing back into the driver or the vehicle, and with a block's divisions and
/// square roots independent of each other the processor overlaps them (one sample at a
/// time, each waited for the next). 64 records are 16 KiB, in the L1 cache still.
const MOTOR_BLOCK: usize = 64;

/// What the run computes from each sample's dynamics: the motor and battery state
/// ([`Powertrain::motor_over`]), the state of charge, the limit lines (physics: the envelope
/// at the sample's shaft speed) and the energy books.
struct MotorPass {
    soc: StateOfCharge,
    books: EnergyBooks,
    limit_segment: usize,
}

impl MotorPass {
    fn new<C: Choices>(pt: &Powertrain<C>) -> Self {
        Self {
            soc: StateOfCharge::new(pt.battery.initial_soc_frac),
            books: EnergyBooks::default(),
            limit_segment: 0,
        }
    }

    /// Complete the records of a block of samples in run order, whose times are the first
    /// of `time` (which goes on to the run's end: `samples_left` samples from the block's
    /// first). Stage by stage — the motor of every record, then the battery's, then the state
    /// of charge, limit lines and books — so that each stage's divisions and square roots
    /// are independent of each other and the processor overlaps them.
    #[inline]
    fn evaluate<C: Choices>(
        &mut self,
        pt: &Powertrain<C>,
        block: &mut [StepRecord],
        time: &[f64],
        samples_left: usize,
    ) {
        pt.motor_over(block);
        for r in block.iter_mut() {
            pt.battery_at(r);
        }
        // Blocks start at multiples of MOTOR_BLOCK, so these fours are the run's from its first
        // sample, and a shorter one is the run's last 1–3 samples.
        for (c, four) in block.chunks_mut(4).enumerate() {
            let mut draws_frac = [0.0; 4];
            for (i, r) in four.iter_mut().enumerate() {
                let j = 4 * c + i;
                let dt_s = if j + 1 < samples_left { time[j + 1] - time[j] } else { 0.0 };
                draws_frac[i] = r.battery_current_a * dt_s * pt.inverse_charge_per_as;
                if !pt.choices().limit_lines_from_cycle {
                    let torque_nm = pt.envelope_torque_nm(r.shaft_speed_radps, &mut self.limit_segment);
                    r.torque_limit_line_nm = torque_nm;
                    r.power_limit_line_w = torque_nm * r.shaft_speed_radps.max(0.0);
                }
                self.books.add(r, dt_s);
            }
            if let [a, b, c, d] = four {
                [a.soc_frac, b.soc_frac, c.soc_frac, d.soc_frac] = self.soc.four(draws_frac);
            } else {
                for (r, &draw_frac) in four.iter_mut().zip(&draws_frac) {
                    r.soc_frac = self.soc.one(draw_frac);
                }
            }
        }
    }
}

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
    /// One sample's record, over its step `dt_s` (0 for the last).
    #[inline]
    fn add(&mut self, r: &StepRecord, dt_s: f64) {
        let wheel = r.applied_force_n * r.step_mean_speed_mps * dt_s;
        let road = r.road_load_n * r.step_mean_speed_mps * dt_s;
        self.wheel_work_j += wheel;
        self.road_load_work_j += road;
        self.work_scale_j += wheel.abs() + road.abs();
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

    /// The books of a whole run's records.
    #[cfg(test)]
    fn of(records: &[StepRecord]) -> Self {
        let mut books = Self::default();
        for (k, r) in records.iter().enumerate() {
            books.add(r, records.get(k + 1).map_or(0.0, |next| next.time_s - r.time_s));
        }
        books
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
    check_loop_stability(&pt.gains, g, steps, settings.driver)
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
    let mass_kg = vehicle.equivalent_mass_kg();
    let steps = (duration_s / dt_s).round() as usize;
    let mut speed_mps = initial_speed_mps;
    let mut out = Vec::with_capacity(steps + 1);
    out.push(speed_mps);
    for _ in 0..steps {
        speed_mps = (speed_mps - road.force_n(speed_mps) / mass_kg * dt_s).max(0.0);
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
    use crate::settings::{DriverModel, FeedForward, Mode};
    use crate::summary::Summary;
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
        let rpm = std::f64::consts::PI / 30.0;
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

    /// The re-associated speed update of the usual sample against the exact step on every
    /// sample: the same trajectory to rounding, on every bundled cycle, both models, both
    /// feed-forwards.
    #[test]
    fn the_usual_sample_path_follows_the_exact_step() {
        let (motor, vehicle, cycles) = fixtures();
        for cycle in &cycles {
            for feed_forward in [FeedForward::RoadLoad, FeedForward::RoadLoadAndInertia] {
                for pedal in [true, false] {
                    let driver = if pedal { DriverModel::Pedal } else { DriverModel::Force };
                    let settings = SimSettings { driver, mode: Mode::Physics, feed_forward };
                    let usual = simulate_with(&vehicle, &motor, cycle, settings, false).unwrap();
                    let exact = simulate_with(&vehicle, &motor, cycle, settings, true).unwrap();
                    let context = format!("{driver:?} {feed_forward:?}");
                    let limits = |t: &SimTrace| t.limits().collect::<Vec<_>>();
                    assert_eq!(limits(&usual), limits(&exact), "{context}");
                    for (a, b) in usual.steps().zip(exact.steps()) {
                        let (a, b) = (a.speed_mps, b.speed_mps);
                        assert!((a - b).abs() <= 1e-9 * a.abs().max(1.0), "{context}: {a} vs {b}");
                    }
                    let (a, b) = (Summary::of(&usual).battery_energy_j, Summary::of(&exact).battery_energy_j);
                    assert!((a - b).abs() <= 1e-9 * a.abs(), "{context}: {a} vs {b}");
                }
            }
        }
    }
}
