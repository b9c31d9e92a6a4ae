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
/// (I·Δt/Q, as a fraction of the capacity): SOC_{k+1} = SOC_k − I_k·Δt_k/Q, carried through
/// the run one subtraction a sample.
#[derive(Debug, Clone, Copy)]
pub(crate) struct StateOfCharge {
    /// At the start of the next sample [fraction].
    soc_frac: f64,
}

impl StateOfCharge {
    /// At the start of a run, at `initial_soc_frac`.
    pub(crate) fn new(initial_soc_frac: f64) -> Self {
        Self { soc_frac: initial_soc_frac }
    }

    /// The state of charge at the start of a sample that draws `draw_frac`; the next
    /// sample's starts `draw_frac` lower.
    #[inline]
    pub(crate) fn next(&mut self, draw_frac: f64) -> f64 {
        let soc_frac = self.soc_frac;
        self.soc_frac -= draw_frac;
        soc_frac
    }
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

    /// SOC_{k+1} = SOC_k − d_k, from the initial value.
    #[test]
    fn state_of_charge_subtracts_each_draw() {
        let mut soc = StateOfCharge::new(0.9);
        assert_eq!(soc.next(0.1).to_bits(), 0.9_f64.to_bits());
        assert_eq!(soc.next(0.2).to_bits(), (0.9_f64 - 0.1).to_bits());
        assert_eq!(soc.next(0.0).to_bits(), ((0.9_f64 - 0.1) - 0.2).to_bits());
    }
}
