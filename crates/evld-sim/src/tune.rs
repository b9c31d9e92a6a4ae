//! PID auto-tuning: Nelder–Mead (argmin) on the tracking error and the command's oscillation.

use crate::cycle::DriveCycle;
use crate::error::SimError;
use crate::limit::Limit;
use crate::motor::Motor;
use crate::pid::PidGains;
use crate::settings::{DriverModel, SimSettings};
use crate::simulate::simulate;
use crate::vehicle::Vehicle;
use argmin::core::{CostFunction, Error, Executor, State};
use argmin::solver::neldermead::NelderMead;
use serde::Serialize;

/// Settings of a tuning run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TuneSettings {
    /// Model and mode of the simulations.
    pub sim: SimSettings,
    /// Weight of the oscillation penalty: cost = RMS error [m/s] + weight·TV/(N·u_scale), with
    /// u_scale 100 % (Model 1) or the peak tractive force (Model 2).
    pub oscillation_weight: f64,
    /// Gains stay within [0, ratio × starting gains].
    pub max_gain_ratio: f64,
    /// Nelder–Mead iterations.
    pub max_iters: u64,
}

impl Default for TuneSettings {
    fn default() -> Self {
        Self { sim: SimSettings::default(), oscillation_weight: 1.0, max_gain_ratio: 20.0, max_iters: 300 }
    }
}

/// Tracking quality of one set of gains over the cycles.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TrackingScore {
    /// The tuning objective.
    pub cost: f64,
    /// RMS speed error over the steps where the motor is not at a limit [m/s].
    pub rms_error_mps: f64,
    /// Total variation of the command per step, in command units.
    pub command_variation_per_step: f64,
    /// Steps at a limit, all cycles.
    pub limited_steps: usize,
}

/// The tuning result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TuneResult {
    /// Gains tuning started from (the vehicle's).
    pub start: PidGains,
    /// Score of the starting gains.
    pub start_score: TrackingScore,
    /// The tuned gains.
    pub tuned: PidGains,
    /// Score of the tuned gains.
    pub tuned_score: TrackingScore,
    /// Nelder–Mead iterations run.
    pub iterations: u64,
}

/// Score `gains` on `cycles`.
pub fn tracking_score(
    vehicle: &Vehicle,
    motor: &Motor,
    cycles: &[DriveCycle],
    settings: &TuneSettings,
    gains: PidGains,
) -> Result<TrackingScore, SimError> {
    let vehicle = vehicle.with_gains(settings.sim.driver, gains)?;
    let u_scale = match settings.sim.driver {
        DriverModel::Pedal => 100.0,
        DriverModel::Force => {
            motor.envelope.peak_torque_nm() * vehicle.tau_per_m() * vehicle.transmission_efficiency_frac()
        }
    };
    let (mut sq, mut n_free, mut tv, mut n, mut limited) = (0.0, 0_usize, 0.0, 0_usize, 0_usize);
    for cycle in cycles {
        let trace = simulate(&vehicle, motor, cycle, &settings.sim)?;
        let records = trace.records();
        for (i, record) in records.iter().enumerate() {
            let error = record.speed_error_mps;
            if record.limit == Limit::None {
                sq += error * error;
                n_free += 1;
            } else {
                limited += 1;
            }
            if i > 0 {
                tv += (record.command - records[i - 1].command).abs();
            }
            n += 1;
        }
    }
    let rms = if n_free > 0 { (sq / n_free as f64).sqrt() } else { f64::INFINITY };
    let variation = tv / n.max(1) as f64;
    Ok(TrackingScore {
        cost: rms + settings.oscillation_weight * variation / u_scale,
        rms_error_mps: rms,
        command_variation_per_step: variation,
        limited_steps: limited,
    })
}

struct Problem<'a> {
    vehicle: &'a Vehicle,
    motor: &'a Motor,
    cycles: &'a [DriveCycle],
    settings: &'a TuneSettings,
    start: PidGains,
}

impl Problem<'_> {
    /// Gains from the search vector: ratios to the starting gains (0 stays 0 → absolute).
    fn gains(&self, x: &[f64]) -> PidGains {
        let scale = |start: f64, r: f64| if start > 0.0 { start * r } else { r };
        PidGains {
            kp: scale(self.start.kp, x[0]),
            ki: scale(self.start.ki, x[1]),
            kd: scale(self.start.kd, x[2]),
        }
    }
}

impl CostFunction for Problem<'_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, x: &Vec<f64>) -> Result<f64, Error> {
        // Outside the bounds: a cost that grows with the distance, so the simplex turns back.
        let excess: f64 =
            x.iter().map(|&r| (-r).max(0.0) + (r - self.settings.max_gain_ratio).max(0.0)).sum();
        if excess > 0.0 {
            return Ok(1e6 * (1.0 + excess));
        }
        // Gains whose loop is unstable at the cycle's step are outside the search space.
        let score = match tracking_score(self.vehicle, self.motor, self.cycles, self.settings, self.gains(x))
        {
            Err(SimError::UnstableDriver { .. }) => return Ok(1e6),
            other => other?,
        };
        Ok(if score.cost.is_finite() { score.cost } else { 1e6 })
    }
}

/// Tune the gains of `settings.sim.driver`, starting from the vehicle's.
pub fn tune_pid(
    vehicle: &Vehicle,
    motor: &Motor,
    cycles: &[DriveCycle],
    settings: &TuneSettings,
) -> Result<TuneResult, SimError> {
    let start =
        crate::driver::driver_gains(vehicle, &motor.envelope, settings.sim.driver, settings.sim.mode).gains;
    let start_score = tracking_score(vehicle, motor, cycles, settings, start)?;
    // Nelder–Mead from the starting gains, then restarted once from its best point with a
    // fresh simplex (a stalled simplex is the method's usual failure).
    let mut best = vec![1.0, 1.0, 1.0];
    let mut iterations = 0;
    for _ in 0..2 {
        let problem = Problem { vehicle, motor, cycles, settings, start };
        let simplex = std::iter::once(best.clone())
            .chain((0..3).map(|k| {
                let mut v = best.clone();
                v[k] = if v[k] > 0.05 { v[k] * 1.6 } else { 0.5 };
                v
            }))
            .collect();
        let solver = NelderMead::new(simplex)
            .with_sd_tolerance(1e-6)
            .map_err(|e| SimError::Tuning(format!("Nelder–Mead set-up: {e}")))?;
        let result = Executor::new(problem, solver)
            .configure(|s| s.max_iters(settings.max_iters))
            .run()
            .map_err(|e| SimError::Tuning(format!("Nelder–Mead: {e}")))?;
        iterations += result.state().get_iter();
        if let Some(p) = result.state().get_best_param() {
            best.clone_from(p);
        }
    }
    let problem = Problem { vehicle, motor, cycles, settings, start };
    let tuned = problem.gains(&best);
    let tuned_score = tracking_score(vehicle, motor, cycles, settings, tuned)?;
    // Never report a result worse than the start.
    let (tuned, tuned_score) =
        if tuned_score.cost <= start_score.cost { (tuned, tuned_score) } else { (start, start_score) };
    // A cost that is not a number, or no iteration run, is no tuning: never written as tuned.
    if !tuned_score.cost.is_finite() || iterations == 0 {
        return Err(SimError::Tuning(format!(
            "no gains were found: the tracking cost is {} after {iterations} Nelder–Mead iterations (a car or motor that cannot follow the cycle: check the vehicle file and the cycle)",
            tuned_score.cost
        )));
    }
    Ok(TuneResult { start, start_score, tuned, tuned_score, iterations })
}
