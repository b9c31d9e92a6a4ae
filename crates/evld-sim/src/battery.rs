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
/// the run.
///
/// The draws are summed four samples at a time: a run's samples in blocks of four from its
/// first ([`Self::four`]: within a block, the start value − the partial sum of the block's
/// draws so far; the running value takes one subtraction a block), so the rounding grows a
/// quarter as fast as with one subtraction a sample; the 1–3 samples after the last whole
/// block one at a time ([`Self::one`]).
#[derive(Debug, Clone, Copy)]
pub(crate) struct StateOfCharge {
    /// At the start of the next block [fraction].
    soc_frac: f64,
}

impl StateOfCharge {
    /// At the start of a run, at `initial_soc_frac`.
    pub(crate) fn new(initial_soc_frac: f64) -> Self {
        Self { soc_frac: initial_soc_frac }
    }

    /// The state of charge at the start of each of a block's four samples, which draw
    /// `draws_frac`.
    #[inline]
    pub(crate) fn four(&mut self, d: [f64; 4]) -> [f64; 4] {
        let s = self.soc_frac;
        let before = [d[0], d[0] + d[1], (d[0] + d[1]) + d[2]];
        self.soc_frac -= before[2] + d[3];
        [s, s - before[0], s - before[1], s - before[2]]
    }

    /// The state of charge at the start of one sample after the last whole block, which
    /// draws `draw_frac`.
    #[inline]
    pub(crate) fn one(&mut self, draw_frac: f64) -> f64 {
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

    /// The running state of charge is the block formula, bit for bit, for every run length
    /// (whole blocks and the 1–3 samples after them): within a block of draws d₀…d₃ the
    /// values are S, S − d₀, S − (d₀ + d₁), S − ((d₀ + d₁) + d₂), and the next block starts
    /// at S − (((d₀ + d₁) + d₂) + d₃); after the last whole block, one subtraction a sample.
    #[test]
    fn state_of_charge_sums_the_draws_four_samples_at_a_time() {
        let draws: Vec<f64> = (0..23).map(|k| 1e-5 * (f64::from(k) * 0.7).sin() + 3.1e-6).collect();
        for len in 0..draws.len() {
            let d = &draws[..len];
            let mut expected = Vec::new();
            let mut start = 0.9;
            let whole = len - len % 4;
            for b in d[..whole].chunks_exact(4) {
                expected.extend([start, start - b[0], start - (b[0] + b[1]), start - ((b[0] + b[1]) + b[2])]);
                start -= ((b[0] + b[1]) + b[2]) + b[3];
            }
            for x in &d[whole..] {
                expected.push(start);
                start -= x;
            }
            let mut soc = StateOfCharge::new(0.9);
            let mut got = Vec::new();
            for block in d.chunks(4) {
                if let &[a, b, c, e] = block {
                    got.extend(soc.four([a, b, c, e]).map(f64::to_bits));
                } else {
                    got.extend(block.iter().map(|&x| soc.one(x).to_bits()));
                }
            }
            assert_eq!(got, expected.iter().map(|x| x.to_bits()).collect::<Vec<_>>(), "{len} samples");
        }
    }
}
