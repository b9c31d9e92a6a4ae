//! A motor whose losses are an efficiency-against-power curve, the form FASTSim and many
//! system-level motor data give: η at fractions of the rated power, the same curve in both
//! directions. L(P) = P·(1/η − 1) motoring and |P|·(1 − η) generating, with η looked up at
//! |P|/P_rated by FASTSim's interpolation (linear between points, or the step to the lower
//! point), the last point's η held beyond the curve.

use crate::error::SimError;
use crate::losses::LossBreakdown;
use crate::motor::LossFunction;

/// How η is read between the curve's points (FASTSim 3's `strategy`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CurveInterpolation {
    /// Linear between the two neighbouring points (`Linear`).
    Linear,
    /// The lower neighbour's value (`Step: Lower`).
    StepLower,
}

/// How a generating (negative) power is looked up.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum GeneratingLookup {
    /// η at |P|/P_rated: one curve for both directions (evld's default for a curve from 0).
    #[default]
    Mirrored,
    /// η at the signed fraction P/P_rated, clamped to the curve's ends: FASTSim 3's reading
    /// of `eff_interp_achieved`. A curve from −1 to 1 gives each direction its own η; a
    /// curve from 0 gives every generating power the η at 0 (FASTSim 3.1 regenerates its
    /// 2020 Bolt EV at 87.36 % on every step of UDDS so).
    Signed,
}

/// η(P/P_rated) and the rated power it is a fraction of.
#[derive(Debug, Clone, PartialEq)]
pub struct PowerCurve {
    rated_power_w: f64,
    fractions: Vec<f64>,
    efficiencies: Vec<f64>,
    interpolation: CurveInterpolation,
    generating: GeneratingLookup,
    name: String,
}

impl PowerCurve {
    /// A curve of efficiencies at output-power fractions (rising, at least two points, the
    /// first at 0 or below, efficiencies in (0, 1]) of `rated_power_w`; `name` says where it
    /// came from. A curve whose first fraction is below 0 is signed (each direction its own
    /// η, [`GeneratingLookup::Signed`]); one from 0 is mirrored unless
    /// [`PowerCurve::with_generating`] says otherwise.
    ///
    /// # Errors
    /// [`SimError::BadParameter`] naming the value out of range.
    pub fn new(
        name: impl Into<String>,
        rated_power_w: f64,
        fractions: Vec<f64>,
        efficiencies: Vec<f64>,
        interpolation: CurveInterpolation,
    ) -> Result<Self, SimError> {
        let bad = |name: &'static str, value: f64, unit: &'static str, rule: &'static str| {
            Err(SimError::BadParameter { name, value, unit, rule })
        };
        if !(rated_power_w.is_finite() && rated_power_w > 0.0) {
            return bad("curve.rated_power_w", rated_power_w, "W", "must be a finite number above 0");
        }
        if fractions.len() < 2 || fractions.len() != efficiencies.len() {
            return bad(
                "curve.points",
                fractions.len() as f64,
                "points",
                "a curve needs at least two points, each a power fraction with an efficiency",
            );
        }
        if fractions[0].is_nan() || fractions[0] > 0.0 {
            return bad(
                "curve.power_fraction",
                fractions[0],
                "-",
                "the first point must be at power fraction 0 (or below, for a signed curve)",
            );
        }
        for w in fractions.windows(2) {
            if !(w[1].is_finite() && w[1] > w[0]) {
                return bad("curve.power_fraction", w[1], "-", "the power fractions must rise");
            }
        }
        for &eta in &efficiencies {
            if !(eta.is_finite() && eta > 0.0 && eta <= 1.0) {
                return bad("curve.efficiency", eta, "(fraction)", "every efficiency must lie in (0, 1]");
            }
        }
        let generating =
            if fractions[0] < 0.0 { GeneratingLookup::Signed } else { GeneratingLookup::Mirrored };
        Ok(Self { rated_power_w, fractions, efficiencies, interpolation, generating, name: name.into() })
    }

    /// The same curve with generating powers looked up by `generating` (a signed curve stays
    /// signed: it has no mirror).
    #[must_use]
    pub fn with_generating(&self, generating: GeneratingLookup) -> Self {
        let generating = if self.fractions[0] < 0.0 { GeneratingLookup::Signed } else { generating };
        Self { generating, ..self.clone() }
    }

    /// How generating powers are looked up.
    pub fn generating(&self) -> GeneratingLookup {
        self.generating
    }

    /// The rated power the fractions are of [W].
    pub fn rated_power_w(&self) -> f64 {
        self.rated_power_w
    }

    /// The same curve for a machine of another rated power (the curve is per unit of power).
    #[must_use]
    pub fn with_rated_power(&self, rated_power_w: f64) -> Self {
        Self { rated_power_w, ..self.clone() }
    }

    /// η at output power `power_w` (either sign) [fraction]: at |P|/P_rated, or at the
    /// signed fraction ([`GeneratingLookup`]), the end points held beyond the curve.
    pub fn efficiency_at(&self, power_w: f64) -> f64 {
        let f = match self.generating {
            GeneratingLookup::Mirrored => power_w.abs() / self.rated_power_w,
            GeneratingLookup::Signed => power_w / self.rated_power_w,
        };
        let (x, y) = (&self.fractions, &self.efficiencies);
        let last = x.len() - 1;
        if f >= x[last] {
            return y[last];
        }
        if f <= x[0] {
            return y[0];
        }
        let i = x.partition_point(|&xi| xi <= f).saturating_sub(1).min(last - 1);
        match self.interpolation {
            CurveInterpolation::StepLower => y[i],
            CurveInterpolation::Linear => y[i] + (y[i + 1] - y[i]) * (f - x[i]) / (x[i + 1] - x[i]),
        }
    }

    /// The loss at output power `power_w` [W]: P·(1/η − 1) motoring, |P|·(1 − η) generating.
    pub fn loss_w(&self, power_w: f64) -> f64 {
        let eta = self.efficiency_at(power_w);
        if power_w > 0.0 { power_w * (1.0 / eta - 1.0) } else { -power_w * (1.0 - eta) }
    }
}

impl LossFunction for PowerCurve {
    fn breakdown(&self, torque_nm: f64, shaft_speed_radps: f64) -> LossBreakdown {
        let loss_w = self.loss_w(torque_nm * shaft_speed_radps);
        LossBreakdown { other_w: loss_w, total_w: loss_w, ..LossBreakdown::default() }
    }

    fn describe(&self) -> String {
        format!("efficiency against power: {} (rated {:.1} kW)", self.name, self.rated_power_w / 1000.0)
    }

    fn covers(&self, torque_nm: f64, shaft_speed_radps: f64) -> bool {
        let p = torque_nm * shaft_speed_radps;
        let top_w = self.rated_power_w * self.fractions[self.fractions.len() - 1];
        match self.generating {
            GeneratingLookup::Mirrored => p.abs() <= top_w,
            GeneratingLookup::Signed => p <= top_w && p >= self.rated_power_w * self.fractions[0],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn curve(interpolation: CurveInterpolation) -> PowerCurve {
        PowerCurve::new("test", 100_000.0, vec![0.0, 0.1, 1.0], vec![0.8, 0.9, 0.95], interpolation).unwrap()
    }

    #[test]
    fn losses_follow_fastsims_definitions_in_both_directions() {
        let c = curve(CurveInterpolation::Linear);
        // 5 kW is half way to the 0.1 point: η = 0.85.
        assert!((c.efficiency_at(5000.0) - 0.85).abs() < 1e-12);
        assert!((c.loss_w(5000.0) - 5000.0 * (1.0 / 0.85 - 1.0)).abs() < 1e-9);
        assert!((c.loss_w(-5000.0) - 5000.0 * 0.15).abs() < 1e-9);
        assert!((c.efficiency_at(2.0e5) - 0.95).abs() < 1e-12);
        assert!(c.loss_w(0.0).abs() < 1e-12);
        let s = curve(CurveInterpolation::StepLower);
        assert!((s.efficiency_at(9000.0) - 0.8).abs() < 1e-12);
        assert!((s.efficiency_at(10_000.0) - 0.9).abs() < 1e-12);
        let b = c.breakdown(50.0, 100.0);
        assert!((b.total_w - c.loss_w(5000.0)).abs() < 1e-12 && b.copper_w.abs() < 1e-300);
    }

    /// FASTSim 3's signed reading: a curve from 0 regenerates at η(0) everywhere, a curve
    /// from −1 gives the generating side its own η.
    #[test]
    fn a_signed_lookup_reads_generating_powers_below_zero() {
        let c = curve(CurveInterpolation::Linear).with_generating(GeneratingLookup::Signed);
        assert!((c.efficiency_at(-50_000.0) - 0.8).abs() < 1e-12);
        assert!((c.loss_w(-50_000.0) - 50_000.0 * 0.2).abs() < 1e-9);
        assert!((c.efficiency_at(5000.0) - 0.85).abs() < 1e-12);
        let signed = PowerCurve::new(
            "s",
            100_000.0,
            vec![-1.0, 0.0, 1.0],
            vec![0.7, 0.8, 0.9],
            CurveInterpolation::Linear,
        )
        .unwrap();
        assert_eq!(signed.generating(), GeneratingLookup::Signed);
        assert!((signed.efficiency_at(-50_000.0) - 0.75).abs() < 1e-12);
        assert_eq!(signed.with_generating(GeneratingLookup::Mirrored).generating(), GeneratingLookup::Signed);
    }

    #[test]
    fn bad_curves_are_refused() {
        let e = PowerCurve::new("t", 1.0, vec![0.0, 0.5, 0.4], vec![0.9; 3], CurveInterpolation::Linear);
        assert!(e.unwrap_err().to_string().contains("rise"));
        let e = PowerCurve::new("t", 1.0, vec![0.0, 1.0], vec![0.9, 1.2], CurveInterpolation::Linear);
        assert!(e.unwrap_err().to_string().contains("efficiency"));
        let e = PowerCurve::new("t", 1.0, vec![0.1, 1.0], vec![0.9, 0.9], CurveInterpolation::Linear);
        assert!(e.unwrap_err().to_string().contains("fraction 0"));
    }
}
