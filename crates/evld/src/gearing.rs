//! A car geared for a motor: the rule of the reference drive (`reference_drive.rs`: the
//! bundled car in calibrate's cycle check, `--weights cycle`, the FASTSim export's use
//! weighting, tune and simulate) and of `simulate --gear-ratio auto` — the motor's top speed
//! covers the cycle's top speed with a 5 % margin.

use crate::error::{Context, Result};
use evld_io::units::radps_to_rpm;
use evld_sim::{MotorEnvelope, Vehicle};

/// The margin of the motor's top speed over the cycle's need.
pub const SPEED_MARGIN: f64 = 1.05;

/// The gear ratio at which `envelope`'s top speed covers `max_speed_mps` with the margin;
/// `None` when the vehicle's own ratio already does (or the cycle stands still).
pub fn ratio_for(vehicle: &Vehicle, max_speed_mps: f64, envelope: &MotorEnvelope) -> Option<f64> {
    let needed_radps = SPEED_MARGIN * vehicle.tau_per_m() * max_speed_mps;
    let top_radps = envelope.max_speed_radps();
    (needed_radps > top_radps && max_speed_mps > 0.0)
        .then(|| vehicle.params().gear_ratio * top_radps / needed_radps)
}

/// `vehicle` with the gear ratio `ratio`.
pub fn with_gear_ratio(vehicle: &Vehicle, ratio: f64) -> Result<Vehicle> {
    let mut params = vehicle.params().clone();
    params.gear_ratio = ratio;
    Vehicle::new(params).with_context(|| format!("the vehicle with gear ratio {ratio}"))
}

/// The car with a gear ratio that lets `envelope`'s top speed cover the cycle's top speed
/// with a 5 % margin, and a line saying so; `None` when its own ratio already does.
pub fn geared_for(
    vehicle: &Vehicle,
    cycle: &evld_sim::DriveCycle,
    envelope: &MotorEnvelope,
) -> Result<Option<(Vehicle, String)>> {
    geared_for_speed(vehicle, cycle.max_speed_mps(), envelope)
}

/// [`geared_for`] a top speed [m/s] (several cycles' highest).
pub fn geared_for_speed(
    vehicle: &Vehicle,
    max_speed_mps: f64,
    envelope: &MotorEnvelope,
) -> Result<Option<(Vehicle, String)>> {
    let Some(ratio) = ratio_for(vehicle, max_speed_mps, envelope) else { return Ok(None) };
    let note = format!(
        "gear ratio {:.2} → {ratio:.2} so that {:.0} rpm covers {:.1} km/h with a 5 % margin",
        vehicle.params().gear_ratio,
        radps_to_rpm(envelope.max_speed_radps()),
        evld_sim::units::mps_to_kmh(max_speed_mps)
    );
    let adapted = with_gear_ratio(vehicle, ratio).context("the car with an adapted gear ratio")?;
    Ok(Some((adapted, note)))
}
