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

/// The state of charge at the start of each sample, from the charge each sample draws
/// (I·Δt/Q, as a fraction of the capacity): SOC_{k+1} = SOC_k − I_k·Δt_k/Q.
///
/// The draws are summed four samples at a time (within a block, the partial sums of its
/// draws; the running value takes one subtraction a block), so the rounding grows a quarter
/// as fast as with one subtraction a sample.
pub(crate) fn state_of_charge_frac(initial_soc_frac: f64, draws_frac: impl Iterator<Item = f64>) -> Vec<f64> {
    let draws: Vec<f64> = draws_frac.collect();
    let mut soc = Vec::with_capacity(draws.len());
    let mut soc_frac = initial_soc_frac;
    let mut blocks = draws.chunks_exact(4);
    for d in &mut blocks {
        let before = [0.0, d[0], d[0] + d[1], (d[0] + d[1]) + d[2]];
        soc.extend(before.iter().map(|b| soc_frac - b));
        soc_frac -= before[3] + d[3];
    }
    for d in blocks.remainder() {
        soc.push(soc_frac);
        soc_frac -= d;
    }
    soc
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
