//! The generic modern traction motor for a car without a map: FASTSim 3.1's efficiency
//! against output power of its 2020 Chevrolet Bolt EV (a PMSM + inverter drive, NREL,
//! BSD-3-Clause; `data/motors/generic/SOURCES.md`), per unit of the car's rated power.
//!
//! Scaling law: the curve is η at fractions of the rated power, so a machine of another power
//! has the same efficiency at the same fraction, and its loss at a given power, L(P) =
//! P·(1/η(P/P_r) − 1), grows only as the fraction it runs at falls. There is no no-load term
//! to multiply: a 400 kW machine at 10 kW carries the loss of a 150 kW one at 10 kW read a
//! little lower on the curve, never twice it (the fault of scaling a map's every loss term by
//! the power factor). The envelope is a constant torque P_r/ω_b up to the base speed and
//! constant power P_r above it, to a top speed at 180 km/h of the car (ω_b a third of it).

use evld_sim::{CurveInterpolation, Motor, MotorLosses, PowerCurve};
use std::sync::Arc;

/// The bundled curve, `power_fraction,efficiency`.
const CURVE_CSV: &str = "bundled:motors/generic/fastsim_bolt_ev_power_curve.csv";

/// The vehicle speed the generic motor's top speed is set at [m/s] (180 km/h).
pub const TOP_SPEED_MPS: f64 = 50.0;

/// Top speed over base speed of the generic envelope.
pub const SPEED_RANGE: f64 = 3.0;

/// The bundled curve at `rated_power_w`.
///
/// # Errors
/// Never for the bundled curve; a rated power out of range is refused.
pub fn power_curve(rated_power_w: f64) -> crate::Result<PowerCurve> {
    let curve = evld_io::read_power_curve(&crate::bundled::bundled(CURVE_CSV))?;
    Ok(PowerCurve::new(
        "FASTSim 3.1's 2020 Chevrolet Bolt EV curve",
        rated_power_w,
        curve.power_fractions,
        curve.efficiencies,
        CurveInterpolation::Linear,
    )?)
}

/// The generic motor in words, at `rated_power_kw`.
pub fn describe(rated_power_kw: f64) -> String {
    format!(
        "generic motor (FASTSim 3.1's 2020 Bolt EV efficiency-against-power curve) at {rated_power_kw} kW"
    )
}

/// The generic motor of rated power `rated_power_w` in a car of speed ratio `tau_per_m`
/// (shaft rad/s per m/s).
///
/// # Errors
/// A rated power or ratio out of range.
pub fn generic_motor(rated_power_w: f64, tau_per_m: f64) -> crate::Result<Motor> {
    let curve = power_curve(rated_power_w)?;
    let top_radps = TOP_SPEED_MPS * tau_per_m;
    let base_radps = top_radps / SPEED_RANGE;
    let envelope = crate::machines::power_envelope(rated_power_w, rated_power_w / base_radps, top_radps)?;
    Ok(Motor { envelope, losses: MotorLosses::Function(Arc::new(curve)) })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_generic_motor_gives_its_rated_power_and_the_bolts_curve() {
        let m = generic_motor(150_000.0, 30.0).unwrap();
        assert!((m.envelope.max_power_w() - 150_000.0).abs() < 1e-6 * 150_000.0);
        let curve = power_curve(150_000.0).unwrap();
        // FASTSim's peak, 0.9876 at 40–60 % of the rated power.
        assert!((curve.efficiency_at(75_000.0) - 0.987_600_645_655_539_6).abs() < 1e-12);
        // Per unit: a machine of twice the power at twice the power has the same efficiency.
        let big = power_curve(300_000.0).unwrap();
        assert!((big.efficiency_at(20_000.0) - curve.efficiency_at(10_000.0)).abs() < 1e-15);
    }
}
