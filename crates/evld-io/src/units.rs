//! Exact unit conversions used at the input/output edge.
//!
//! The simulation itself is SI throughout; readers and writers call these and nothing else,
//! so a conversion factor exists in exactly one place.

use std::f64::consts::PI;

/// km/h per m/s.
pub const KMH_PER_MPS: f64 = 3.6;
/// m/s per mph (exact: 1 mile = 1609.344 m).
pub const MPS_PER_MPH: f64 = 1609.344 / 3600.0;

/// Revolutions per minute to radians per second.
pub fn rpm_to_radps(speed_rpm: f64) -> f64 {
    speed_rpm * PI / 30.0
}

/// Radians per second to revolutions per minute.
pub fn radps_to_rpm(speed_radps: f64) -> f64 {
    speed_radps * 30.0 / PI
}

/// Kilometres per hour to metres per second.
pub fn kmh_to_mps(speed_kmh: f64) -> f64 {
    speed_kmh / KMH_PER_MPS
}

/// Kilograms per pound (exact, the international avoirdupois pound).
pub const KG_PER_LB: f64 = 0.453_592_37;

/// Newtons per pound-force (0.45359237 kg · 9.80665 m/s², exact).
pub const N_PER_LBF: f64 = KG_PER_LB * 9.806_65;

/// Metres per mile (exact, the international mile).
pub const M_PER_MILE: f64 = 1609.344;

/// Joules per kilowatt-hour.
pub const J_PER_KWH: f64 = 3.6e6;

/// The overall gear ratio (motor turns per wheel turn) of an N/V ratio [motor rpm per mph]
/// on wheels of radius `wheel_radius_m`: ω_motor/v = N/V·(2π/60)/(0.44704 m/s per mph), and
/// the gear ratio is that times the wheel radius.
pub fn gear_ratio_of_nv(nv_rpm_per_mph: f64, wheel_radius_m: f64) -> f64 {
    nv_rpm_per_mph * (std::f64::consts::PI / 30.0) / MPS_PER_MPH * wheel_radius_m
}

/// Metres per second to kilometres per hour.
pub fn mps_to_kmh(speed_mps: f64) -> f64 {
    speed_mps * KMH_PER_MPS
}

/// Miles per hour to metres per second.
pub fn mph_to_mps(speed_mph: f64) -> f64 {
    speed_mph * MPS_PER_MPH
}

/// Percent to fraction.
pub fn pct_to_frac(value_pct: f64) -> f64 {
    value_pct / 100.0
}

/// Fraction to percent.
pub fn frac_to_pct(value_frac: f64) -> f64 {
    value_frac * 100.0
}

/// Joules to watt-hours.
pub fn j_to_wh(energy_j: f64) -> f64 {
    energy_j / 3600.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn conversions_are_exact_and_invert() {
        assert_relative_eq!(rpm_to_radps(30.0), PI, max_relative = 1e-15);
        assert_relative_eq!(radps_to_rpm(rpm_to_radps(12_000.0)), 12_000.0, max_relative = 1e-15);
        assert_relative_eq!(kmh_to_mps(36.0), 10.0, max_relative = 1e-15);
        assert_relative_eq!(mps_to_kmh(kmh_to_mps(131.3)), 131.3, max_relative = 1e-15);
        assert_relative_eq!(mph_to_mps(1.0), 0.447_04, max_relative = 1e-15);
        assert_relative_eq!(pct_to_frac(95.5), 0.955, max_relative = 1e-15);
        assert_relative_eq!(frac_to_pct(pct_to_frac(93.21)), 93.21, max_relative = 1e-15);
        assert_relative_eq!(j_to_wh(7200.0), 2.0, max_relative = 1e-15);
    }
}
