//! The bundled car geared for a motor: the policy calibrate's cycle check, `--weights cycle`
//! and the FASTSim export's use weighting share.

use crate::error::{Context, Result};
use evld_io::units::radps_to_rpm;
use evld_sim::MotorEnvelope;

/// The bundled car with a gear ratio that lets `envelope`'s top speed cover the cycle's top
/// speed with a 5 % margin, and a line saying so; `None` when its own ratio already does.
pub fn geared_for(
    vehicle: &evld_sim::Vehicle,
    cycle: &evld_sim::DriveCycle,
    envelope: &MotorEnvelope,
) -> Result<Option<(evld_sim::Vehicle, String)>> {
    let needed_radps = 1.05 * vehicle.tau_per_m() * cycle.max_speed_mps();
    let top_radps = envelope.max_speed_radps();
    if needed_radps <= top_radps || cycle.max_speed_mps() <= 0.0 {
        return Ok(None);
    }
    let mut params = vehicle.params().clone();
    let old_ratio = params.gear_ratio;
    params.gear_ratio = old_ratio * top_radps / needed_radps;
    let note = format!(
        "gear ratio {old_ratio:.2} → {:.2} so that {:.0} rpm covers {:.1} km/h with a 5 % margin",
        params.gear_ratio,
        radps_to_rpm(top_radps),
        cycle.max_speed_mps() * 3.6
    );
    let adapted = evld_sim::Vehicle::new(params).context("the bundled car with an adapted gear ratio")?;
    Ok(Some((adapted, note)))
}
