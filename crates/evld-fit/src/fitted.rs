//! A fitted loss model as the simulation uses it: the basis terms, each region's
//! coefficients and the boundary between the regions, evaluated at (T, ω) — from a
//! calibration in this process, or from its fit.json.

use crate::basis::LossBasis;
use crate::calibrate::Calibration;
use crate::coverage::PointCoverage;
use crate::interpolate::LossInterpolator;
use crate::sem::Quadrants;
use evld_sim::exact::{is_nonzero, is_zero, same_bits};
use evld_sim::{LossBreakdown, LossFunction};

/// A fitted loss model: P_loss = Σ c_j·term_j(T, ω) with the coefficients of the region that
/// holds ω (one region, or the constant-torque region up to and including the base speed and
/// the constant-power region above it, as the calibration assigns its points).
#[derive(Debug, Clone, PartialEq)]
pub struct FittedLosses {
    basis: LossBasis,
    regions: Vec<Vec<f64>>,
    base_speed_radps: Option<f64>,
    label: String,
    measured: Quadrants,
    coverage: Option<PointCoverage>,
}

/// Why a fitted model cannot be assembled.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct FittedLossesError(String);

impl FittedLossesError {
    /// An error saying `why`.
    pub fn new(why: impl Into<String>) -> Self {
        Self(why.into())
    }
}

impl FittedLosses {
    /// A model of `basis` with one coefficient vector per region (one region, or two with
    /// `base_speed_radps`); `label` says where it comes from in outputs.
    ///
    /// # Errors
    /// When the region count and the boundary disagree, a region's coefficient count is not
    /// the basis's, or a coefficient, exponent, scale or the boundary is not finite.
    pub fn new(
        basis: LossBasis,
        regions: Vec<Vec<f64>>,
        base_speed_radps: Option<f64>,
        label: impl Into<String>,
    ) -> Result<Self, FittedLossesError> {
        let fail = |why: String| Err(FittedLossesError(why));
        match (regions.len(), base_speed_radps) {
            (1, None) => {}
            (2, Some(w)) if w.is_finite() && w > 0.0 => {}
            (2, Some(w)) => return fail(format!("the base speed {w} rad/s must be a finite number above 0")),
            (2, None) => return fail("two regions need the base speed between them".into()),
            (n, _) => return fail(format!("{n} regions: a fitted model has one, or two with a base speed")),
        }
        for term in &basis.terms {
            let numbers =
                [term.torque_exponent, term.speed_exponent, term.torque_scale_nm, term.speed_scale_radps];
            if numbers.iter().any(|x| !x.is_finite())
                || term.torque_scale_nm <= 0.0
                || term.speed_scale_radps <= 0.0
            {
                return fail(format!("term `{}`: exponents must be finite and scales above 0", term.name));
            }
        }
        for (i, coefficients) in regions.iter().enumerate() {
            if coefficients.len() != basis.terms.len() {
                return fail(format!(
                    "region {}: {} coefficients for {} terms",
                    i + 1,
                    coefficients.len(),
                    basis.terms.len()
                ));
            }
            if let Some((term, c)) = basis.terms.iter().zip(coefficients).find(|(_, c)| !c.is_finite()) {
                return fail(format!(
                    "region {}: coefficient `{}` = {c} is not a finite number",
                    i + 1,
                    term.name
                ));
            }
        }
        Ok(Self {
            basis,
            regions,
            base_speed_radps,
            label: label.into(),
            measured: Quadrants::Both,
            coverage: None,
        })
    }

    /// The same model fitted on the points of `measured` only: the other quadrant is its
    /// mirror image (ADVISOR's convention: the generating loss at −T is the motoring loss at
    /// T, and the other way round), said so in its label.
    #[must_use]
    pub fn measured_in(mut self, measured: Quadrants) -> Self {
        self.measured = measured;
        self
    }

    /// The quadrants the model's points covered.
    pub fn measured(&self) -> Quadrants {
        self.measured
    }

    /// The same model with the region its points covered: outside it,
    /// [`LossFunction::covers`] says the model extrapolates (without one, a model covers
    /// everywhere, as a formula given by hand does).
    #[must_use]
    pub fn with_coverage(mut self, coverage: Option<PointCoverage>) -> Self {
        self.coverage = coverage;
        self
    }

    /// The region the model's points covered, when known.
    pub fn coverage(&self) -> Option<&PointCoverage> {
        self.coverage.as_ref()
    }

    /// The torque at which the model is evaluated for `torque_nm`: itself in a measured
    /// quadrant, its mirror image in the other.
    fn measured_torque_nm(&self, torque_nm: f64) -> f64 {
        match self.measured {
            Quadrants::Both => torque_nm,
            Quadrants::Motoring => torque_nm.abs(),
            Quadrants::Generating => -torque_nm.abs(),
        }
    }

    /// The model a calibration fitted.
    pub fn from_calibration(calibration: &Calibration, label: impl Into<String>) -> Self {
        Self {
            basis: calibration.basis.clone(),
            regions: calibration.regions.iter().map(|r| r.coefficients.clone()).collect(),
            base_speed_radps: calibration.base_speed_radps().filter(|_| calibration.regions.len() == 2),
            label: label.into(),
            measured: calibration.quadrants,
            coverage: None,
        }
    }

    /// The coefficients of the region that holds `shaft_speed_radps`.
    fn coefficients_at(&self, shaft_speed_radps: f64) -> &[f64] {
        let index = match self.base_speed_radps {
            Some(base) if shaft_speed_radps > base => 1,
            _ => 0,
        };
        &self.regions[index.min(self.regions.len() - 1)]
    }

    /// Loss at (T, ω) [W].
    pub fn loss_w(&self, torque_nm: f64, shaft_speed_radps: f64) -> f64 {
        let torque_nm = self.measured_torque_nm(torque_nm);
        self.basis.loss_w(self.coefficients_at(shaft_speed_radps), torque_nm, shaft_speed_radps)
    }

    /// The basis.
    pub fn basis(&self) -> &LossBasis {
        &self.basis
    }

    /// The base speed between two regions [rad/s].
    pub fn base_speed_radps(&self) -> Option<f64> {
        self.base_speed_radps
    }
}

impl LossFunction for FittedLosses {
    /// Each term's share in the thesis's buckets by its exponents: T⁰ω⁰ base, Tᵃ copper, ωᵇ
    /// iron (ω³ windage), mixed terms other; a free-signed family's total in other.
    fn breakdown(&self, torque_nm: f64, shaft_speed_radps: f64) -> LossBreakdown {
        if !self.splits_terms() {
            // A free-signed family's terms are not losses apart: the total only, as a map's.
            let total_w = self.loss_w(torque_nm, shaft_speed_radps);
            return LossBreakdown { other_w: total_w, total_w, ..LossBreakdown::default() };
        }
        let mut b = LossBreakdown::default();
        let torque_nm = self.measured_torque_nm(torque_nm);
        for (term, c) in self.basis.terms.iter().zip(self.coefficients_at(shaft_speed_radps)) {
            let w = c * term.value(torque_nm, shaft_speed_radps);
            let (a, e) = (term.torque_exponent, term.speed_exponent);
            match (is_zero(a), is_zero(e)) {
                (true, true) => b.base_w += w,
                (false, true) => b.copper_w += w,
                (true, false) if same_bits(e, 3.0) => b.windage_w += w,
                (true, false) => b.iron_w += w,
                (false, false) => b.other_w += w,
            }
        }
        b.total_w = self.loss_w(torque_nm, shaft_speed_radps);
        b
    }

    /// A physical family's terms (each held ≥ 0, in |T|) are its base, copper, iron and
    /// windage losses; a free-signed family's (poly3, a custom basis) are not losses apart.
    fn splits_terms(&self) -> bool {
        self.basis.terms.iter().all(|t| t.non_negative && !t.signed_torque)
    }

    fn covers(&self, torque_nm: f64, shaft_speed_radps: f64) -> bool {
        self.coverage.as_ref().is_none_or(|c| c.covers(torque_nm, shaft_speed_radps))
    }

    fn describe(&self) -> String {
        match self.measured {
            Quadrants::Both => self.label.clone(),
            Quadrants::Motoring => format!(
                "{}; fitted on motoring points only: generating loss at −T taken as the motoring loss at T (mirrored, ADVISOR's convention)",
                self.label
            ),
            Quadrants::Generating => format!(
                "{}; fitted on generating points only: motoring loss at T taken as the generating loss at −T (mirrored)",
                self.label
            ),
        }
    }
}

/// The motor map's own losses, interpolated (as `--efficiency-from map`), for the simulation:
/// the total only, in [`LossBreakdown::other_w`].
#[derive(Debug, Clone)]
pub struct InterpolatedLosses {
    interpolator: LossInterpolator,
    coverage: PointCoverage,
    label: String,
}

impl InterpolatedLosses {
    /// The map's losses through `interpolator`; `label` names the map in outputs.
    pub fn new(interpolator: LossInterpolator, label: impl Into<String>) -> Self {
        Self { coverage: interpolator.coverage(), interpolator, label: label.into() }
    }
}

impl LossFunction for InterpolatedLosses {
    fn breakdown(&self, torque_nm: f64, shaft_speed_radps: f64) -> LossBreakdown {
        let total_w = self.interpolator.loss_w(torque_nm, shaft_speed_radps);
        // A map says nothing at rest with no torque: no loss there.
        let total_w = if is_nonzero(torque_nm) || shaft_speed_radps > 0.0 { total_w } else { 0.0 };
        LossBreakdown { other_w: total_w, total_w, ..LossBreakdown::default() }
    }

    fn describe(&self) -> String {
        self.label.clone()
    }

    fn covers(&self, torque_nm: f64, shaft_speed_radps: f64) -> bool {
        self.coverage.covers(torque_nm, shaft_speed_radps)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::basis::Family;
    use crate::calibrate::{FitSettings, Regions, Weighting, calibrate};
    use crate::sem::{LossMap, Quadrants};
    use evld_sim::{EfficiencyMap, MapPoint, motor_efficiency_frac};

    /// A map from a known two-part loss model, on speed lines.
    fn map() -> LossMap {
        let mut points = Vec::new();
        for i in 1..=12 {
            let w = 100.0 * f64::from(i);
            for j in 1..=8 {
                let t = 12.0 * f64::from(j) * if w > 600.0 { 600.0 / w } else { 1.0 };
                let loss = 250.0 + 0.3 * t * t + 1.2 * w + 2e-7 * w * w * w + 1e-8 * (t * w).powi(2);
                let efficiency_frac = motor_efficiency_frac(t * w, loss).unwrap();
                points.push(MapPoint { shaft_speed_radps: w, torque_nm: t, efficiency_frac });
            }
        }
        LossMap::from_map(&EfficiencyMap::new(points).unwrap(), Quadrants::Both)
    }

    /// The simulation's model of a calibration is the calibration's, to the bit, at every
    /// map point: every family, one and two regions.
    #[test]
    fn a_calibrations_fitted_losses_are_its_own() {
        let loss_map = map();
        for family in [Family::Thesis, Family::ThesisFw, Family::Polito, Family::Poly3] {
            for regions in [Regions::One, Regions::Two { base_speed_radps: 600.0, continuity: true }] {
                let basis = family.basis(1.0, 100.0, 1200.0);
                let settings =
                    FitSettings { regions, weighting: Weighting::Uniform, ..FitSettings::default() };
                let fit = calibrate(&loss_map, &basis, &settings).unwrap();
                let fitted = FittedLosses::from_calibration(&fit, "test");
                for p in &loss_map.points {
                    let (a, b) = (
                        fitted.loss_w(p.torque_nm, p.shaft_speed_radps),
                        fit.loss_w(p.torque_nm, p.shaft_speed_radps),
                    );
                    assert_eq!(a.to_bits(), b.to_bits(), "{family:?} {regions:?}");
                    let parts = fitted.breakdown(p.torque_nm, p.shaft_speed_radps);
                    let sum = parts.base_w + parts.copper_w + parts.iron_w + parts.windage_w + parts.other_w;
                    assert!((sum - parts.total_w).abs() <= 1e-9 * parts.total_w.abs().max(1.0), "{family:?}");
                }
            }
        }
    }

    #[test]
    fn inconsistent_models_are_refused() {
        let basis = Family::Thesis.basis(1.0, 1.0, 1.0);
        assert!(FittedLosses::new(basis.clone(), vec![vec![1.0; 4]], None, "").is_ok());
        for (regions, base) in [
            (vec![vec![1.0; 4]; 2], None),
            (vec![vec![1.0; 4]; 2], Some(f64::NAN)),
            (vec![vec![1.0; 3]], None),
            (vec![vec![f64::INFINITY, 1.0, 1.0, 1.0]], None),
            (vec![], None),
        ] {
            assert!(
                FittedLosses::new(basis.clone(), regions.clone(), base, "").is_err(),
                "{regions:?} {base:?}"
            );
        }
    }
}
