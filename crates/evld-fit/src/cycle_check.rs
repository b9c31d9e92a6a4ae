//! The cycle-energy check of a calibration: drive a cycle with the motor's envelope and
//! compare the battery energy with the fitted model's losses against the map's own
//! (interpolated) losses, unless the run is not one to print.

use crate::calibrate::Calibration;
use crate::interpolate::LossInterpolator;
use evld_sim::{
    DriveCycle, LossCoverage, LossModel, Motor, MotorEnvelope, SimError, SimSettings, Summary, Vehicle,
    battery_energy_with, simulate,
};

/// The check's run must follow the cycle within this RMS speed error where the motor is not
/// at a limit [m/s] (the thesis car with the stand-in: 0.56 m/s).
pub const MAX_CHECK_RMS_ERROR_MPS: f64 = 1.0;
/// … and, where the motor never reached a limit, within this fraction of the cycle's
/// distance (a shortfall at the motor's limits is the motor's, a physical result).
pub const MAX_CHECK_DISTANCE_ERROR: f64 = 0.02;

/// What the check found.
#[derive(Debug, Clone, PartialEq)]
pub enum CycleEnergyCheck {
    /// The cycle cannot be simulated with this motor and vehicle.
    NotSimulated(SimError),
    /// The run does not follow the cycle (or gains energy): it is not printed as a result.
    DoesNotFollow(CycleRun),
    /// The run follows the cycle: the energies to compare.
    Done(CycleRun),
}

/// The simulated run's figures (EV Model 1, physics, the thesis's losses for the dynamics).
#[derive(Debug, Clone, PartialEq)]
pub struct CycleRun {
    /// Distance driven [m].
    pub distance_m: f64,
    /// |distance driven − the cycle's| / the cycle's [fraction].
    pub distance_error_frac: f64,
    /// RMS speed error where the motor is not at a limit [m/s].
    pub rms_error_unlimited_mps: f64,
    /// Samples at the motor's limits.
    pub limited_steps: usize,
    /// Battery energy with the fitted model's losses [J].
    pub model_energy_j: f64,
    /// Battery energy with the map's own losses, interpolated; `None` when the map has too
    /// few points to interpolate [J].
    pub map_energy_j: Option<f64>,
    /// The time with torque and the fitted model's loss energy outside the points fitted
    /// (their [`crate::PointCoverage`]); `None` when the map has too few points to tell.
    pub outside_points: Option<LossCoverage>,
    /// Each term's part of the fitted model's loss energy over the run [J], in the basis's
    /// order (they sum to the model's loss energy).
    pub term_loss_energy_j: Vec<f64>,
}

impl CycleRun {
    /// Whether the car falls short of the cycle's distance by more than
    /// [`MAX_CHECK_DISTANCE_ERROR`] (at the motor's limits, when the run is [`CycleEnergyCheck::Done`]).
    pub fn falls_short(&self) -> bool {
        self.distance_error_frac > MAX_CHECK_DISTANCE_ERROR
    }
}

/// Drive `cycle` with `vehicle` and `envelope` (EV Model 1, physics mode; the dynamics do not
/// depend on the losses) and evaluate the battery energy with `fit`'s losses and with the
/// measured map's own (`map`: its interpolation, built once by the caller; `None` when the
/// map cannot be interpolated).
pub fn cycle_energy_check(
    vehicle: &Vehicle,
    envelope: &MotorEnvelope,
    cycle: &DriveCycle,
    fit: &Calibration,
    map: Option<&LossInterpolator>,
) -> CycleEnergyCheck {
    let motor = Motor { envelope: envelope.clone(), losses: LossModel::THESIS.into() };
    let trace = match simulate(vehicle, &motor, cycle, &SimSettings::default()) {
        Ok(trace) => trace,
        Err(e) => return CycleEnergyCheck::NotSimulated(e),
    };
    let summary = Summary::of(&trace);
    let model_energy_j = battery_energy_with(&trace, |t, w| fit.loss_w(t, w));
    // Each term's energy through the one integrator: the battery energy with that term's
    // loss alone, less that with none (the sum is linear in the loss).
    let lossless_j = battery_energy_with(&trace, |_, _| 0.0);
    let term_loss_energy_j = (0..fit.basis.terms.len())
        .map(|k| battery_energy_with(&trace, |t, w| fit.term_losses_w(t, w)[k]) - lossless_j)
        .collect();
    let distance_error_frac = (summary.distance_m - cycle.distance_m()).abs() / cycle.distance_m().max(1.0);
    let mut run = CycleRun {
        distance_m: summary.distance_m,
        distance_error_frac,
        rms_error_unlimited_mps: summary.rms_error_unlimited_mps,
        limited_steps: summary.limited_steps,
        model_energy_j,
        map_energy_j: None,
        outside_points: None,
        term_loss_energy_j,
    };
    // A run whose battery gains energy over the cycle, or that does not follow the cycle (a
    // driver oscillating with this motor at the cycle's step), is never printed as a result.
    let follows = run.rms_error_unlimited_mps <= MAX_CHECK_RMS_ERROR_MPS
        && (!run.falls_short() || run.limited_steps > 0);
    if model_energy_j.is_nan() || model_energy_j <= 0.0 || !follows {
        return CycleEnergyCheck::DoesNotFollow(run);
    }
    if let Some(interp) = map {
        run.map_energy_j = Some(battery_energy_with(&trace, |t, w| interp.loss_w(t, w)));
        let coverage = interp.coverage();
        run.outside_points = Some(trace.loss_coverage_with(
            |t, w| coverage.covers(t, w),
            |r| fit.loss_w(r.torque_nm, r.shaft_speed_radps),
        ));
    }
    CycleEnergyCheck::Done(run)
}
