//! Battery: a constant open-circuit voltage behind an internal resistance.

use crate::vehicle::BatteryParams;

/// Current drawn for a terminal power, and whether the pack could deliver it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BatteryDraw {
    /// Current out of the pack, positive when discharging [A].
    pub current_a: f64,
    /// False when the power exceeds the pack's maximum V_oc²/(4R); the current is then
    /// the one of maximum power, V_oc/(2R).
    pub deliverable: bool,
}

/// Solve P = V_oc·I − R·I² for the smaller root I (the physical one).
///
/// I = (V_oc − √(V_oc² − 4·R·P)) / (2·R), and I = P/V_oc when R = 0.
#[inline]
pub fn battery_current(params: &BatteryParams, terminal_power_w: f64) -> BatteryDraw {
    let v = params.open_circuit_voltage_v;
    let r = params.internal_resistance_ohm;
    if r <= 0.0 {
        return BatteryDraw { current_a: terminal_power_w / v, deliverable: true };
    }
    let discriminant = v * v - 4.0 * r * terminal_power_w;
    if discriminant < 0.0 {
        return BatteryDraw { current_a: v / (2.0 * r), deliverable: false };
    }
    // Rationalised form, accurate for small |P|: 2P / (V + √disc).
    BatteryDraw { current_a: 2.0 * terminal_power_w / (v + discriminant.sqrt()), deliverable: true }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn current_satisfies_power_balance() {
        let b = BatteryParams::default();
        for p in [-30_000.0, -10.0, 0.0, 5.0, 30_000.0] {
            let draw = battery_current(&b, p);
            assert!(draw.deliverable);
            let i = draw.current_a;
            let p_back = b.open_circuit_voltage_v * i - b.internal_resistance_ohm * i * i;
            assert_relative_eq!(p_back, p, epsilon = 1e-9, max_relative = 1e-12);
        }
        assert!(!battery_current(&b, 1.0e6).deliverable);
    }
}
