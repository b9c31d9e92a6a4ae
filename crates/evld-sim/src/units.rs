//! Exact unit conversions, named: the one home of every conversion factor.
//!
//! The simulation is SI throughout; the readers and writers (evld-io), the report's axes
//! (evld-report) and the outputs' texts (evld) call these and nothing else, so a factor exists
//! in exactly one place (`tests/architecture.rs` greps the crates for a second copy).

use std::f64::consts::PI;

/// km/h per m/s.
pub const KMH_PER_MPS: f64 = 3.6;
/// Metres per mile (exact, the international mile).
pub const M_PER_MILE: f64 = 1609.344;
/// Seconds per hour.
pub const S_PER_H: f64 = 3600.0;
/// m/s per mph (exact: 1 mile = 1609.344 m).
pub const MPS_PER_MPH: f64 = M_PER_MILE / S_PER_H;
/// rad/s per rpm (2π/60).
pub const RADPS_PER_RPM: f64 = PI / 30.0;
/// Kilograms per pound (exact, the international avoirdupois pound).
pub const KG_PER_LB: f64 = 0.453_592_37;
/// Standard gravity g [m/s²] (ISO 80000-3; the pound-force's too).
pub const STANDARD_GRAVITY_MPS2: f64 = 9.806_65;
/// Newtons per pound-force (0.45359237 kg · 9.80665 m/s², exact).
pub const N_PER_LBF: f64 = KG_PER_LB * STANDARD_GRAVITY_MPS2;
/// Metres per foot (exact).
pub const M_PER_FT: f64 = 0.3048;
/// Newton-metres per pound-force foot (exact: 1.3558179483314004).
pub const NM_PER_LBF_FT: f64 = N_PER_LBF * M_PER_FT;
/// Joules per watt-hour.
pub const J_PER_WH: f64 = S_PER_H;
/// Joules per kilowatt-hour.
pub const J_PER_KWH: f64 = 1000.0 * J_PER_WH;
/// Coulombs (ampere-seconds) per ampere-hour.
pub const C_PER_AH: f64 = S_PER_H;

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

/// Metres per second to kilometres per hour.
pub fn mps_to_kmh(speed_mps: f64) -> f64 {
    speed_mps * KMH_PER_MPS
}

/// Miles per hour to metres per second.
pub fn mph_to_mps(speed_mph: f64) -> f64 {
    speed_mph * MPS_PER_MPH
}

/// The overall gear ratio (motor turns per wheel turn) of an N/V ratio [motor rpm per mph]
/// on wheels of radius `wheel_radius_m`: ω_motor/v = N/V·(2π/60)/(0.44704 m/s per mph), and
/// the gear ratio is that times the wheel radius.
pub fn gear_ratio_of_nv(nv_rpm_per_mph: f64, wheel_radius_m: f64) -> f64 {
    nv_rpm_per_mph * RADPS_PER_RPM / MPS_PER_MPH * wheel_radius_m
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
    energy_j / J_PER_WH
}

/// Joules to kilowatt-hours.
pub fn j_to_kwh(energy_j: f64) -> f64 {
    energy_j / J_PER_KWH
}

/// Seconds to hours.
pub fn s_to_h(duration_s: f64) -> f64 {
    duration_s / S_PER_H
}

/// An energy per distance in J/m as Wh/km (1 J/m = 1000 J/km = 1/3.6 Wh/km).
pub fn j_per_m_to_wh_per_km(energy_j_per_m: f64) -> f64 {
    energy_j_per_m / 3.6
}

/// Watts to kilowatts.
pub fn w_to_kw(power_w: f64) -> f64 {
    power_w / 1000.0
}

/// The mechanical power of `torque_nm` at `speed_rpm`, in kW.
pub fn shaft_power_kw(torque_nm: f64, speed_rpm: f64) -> f64 {
    w_to_kw(torque_nm * rpm_to_radps(speed_rpm))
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
        assert_relative_eq!(j_to_kwh(3.6e6), 1.0, max_relative = 1e-15);
        assert_relative_eq!(j_per_m_to_wh_per_km(360.0), 100.0, max_relative = 1e-15);
        assert_relative_eq!(s_to_h(5400.0), 1.5, max_relative = 1e-15);
        assert_relative_eq!(NM_PER_LBF_FT, 1.355_817_948_331_400_4, max_relative = 1e-15);
        assert_relative_eq!(N_PER_LBF, 4.448_221_615_260_5, max_relative = 1e-15);
        assert_relative_eq!(shaft_power_kw(100.0, 3000.0), 10.0 * PI, max_relative = 1e-15);
    }
}
