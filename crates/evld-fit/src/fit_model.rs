//! fit.json's `model` object (schema version 1): the fitted loss model stated completely —
//! family, terms with exponents, normalisations and units, regions with their speed ranges
//! and coefficients, the boundary, the envelope used and the range of the points fitted — so
//! that it can be evaluated outside evld (`evld export`, `simulate --losses FIT.json`).
//! `docs/fit.schema.json` is its JSON Schema; the tests validate every fit.json against it.

use crate::{
    Calibration, FittedLosses, FittedLossesError, LossBasis, LossInterpolator, LossPoint, PointCoverage,
    Quadrants, Term,
};
use evld_sim::MotorEnvelope;
use evld_sim::exact::is_zero;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The fit.json schema version this evld writes.
pub const FIT_SCHEMA_VERSION: u32 = 1;

/// The largest torque or speed exponent of a model's term.
pub const MAX_EXPONENT: f64 = 8.0;

/// A model's terms may not reach this loss at the envelope's corner [W] (a terawatt: no
/// motor's; a coefficient of 1e308 is a typing error, not a fit).
pub const MAX_LOSS_W: f64 = 1e12;

/// The fitted model, as fit.json's `model`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FitModel {
    /// Family name (`thesis`, `thesis+fw`, `poly3`, …).
    pub family: String,
    /// The formula with the coefficient names.
    pub formula: String,
    /// P_loss = Σ c_j·t_j(T, ω), t_j = (T'/T_s)^a·(ω/ω_s)^b with T' = |T| (or T, signed).
    pub terms: Vec<ModelTerm>,
    /// One region, or the constant-torque region up to and including the base speed and the
    /// constant-power region above it.
    pub regions: Vec<ModelRegion>,
    /// The boundary between two regions [rad/s].
    pub base_speed_radps: Option<f64>,
    /// The torque envelope used [rad/s, N·m].
    pub envelope: ModelEnvelope,
    /// The range of the points fitted: the model is valid inside it and under the envelope.
    pub valid_range: ValidRange,
    /// The region the points fitted cover (their speed lines' torques, or their hull), per
    /// quadrant: outside it the model extrapolates, and a run says for how long (fit.json of
    /// evld before this field: none, the model is taken to cover everywhere).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coverage: Option<PointCoverage>,
    /// The quadrants of the points fitted (`both`, `motoring`, `generating`): a model of
    /// one quadrant's points says nothing measured about the other.
    pub quadrants: String,
    /// Where the model was certified physical (fit.json of evld before this field: none).
    #[serde(default)]
    pub certified: Option<ModelCertificate>,
    /// The winding temperature the map was measured at [°C] (`calibrate
    /// --map-winding-temp-c`), when recorded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub map_winding_temp_c: Option<f64>,
}

/// Copper's resistance temperature coefficient at 20 °C [1/K].
pub const COPPER_TEMP_COEFFICIENT_PER_K: f64 = 0.00393;

/// The winding resistance at `winding_temp_c` over that at `map_temp_c`:
/// (1 + α(θ − 20 °C)) / (1 + α(θ_map − 20 °C)).
pub fn winding_resistance_ratio(winding_temp_c: f64, map_temp_c: f64, alpha_per_k: f64) -> f64 {
    (1.0 + alpha_per_k * (winding_temp_c - 20.0)) / (1.0 + alpha_per_k * (map_temp_c - 20.0))
}

/// What the fit's shape constraints certified: the model's shape on a grid under the
/// envelope, checked on a grid 4× finer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelCertificate {
    /// `none`, `nonnegative` (loss ≥ 0) or `monotone` (also non-decreasing in |T| and ω).
    pub shape: String,
    /// Quadrants certified: `both` or `motoring`.
    pub quadrants: String,
    /// Speeds certified: 0 to this [rad/s].
    pub max_speed_radps: f64,
    /// |T| certified up to the envelope's torque, at most this [N·m].
    pub peak_torque_nm: f64,
    /// Constraint grid: speeds × torques per quadrant.
    pub grid: [usize; 2],
    /// Check grid: speeds × torques per quadrant.
    pub check_grid: [usize; 2],
    /// Lowest predicted loss on the check grid [W].
    pub min_loss_w: Option<f64>,
    /// Every requirement of the shape met on the check grid.
    pub holds: bool,
}

/// One term of the model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelTerm {
    /// Coefficient name.
    pub name: String,
    /// Torque exponent a.
    pub torque_exponent: f64,
    /// Speed exponent b.
    pub speed_exponent: f64,
    /// The signed torque (odd powers tell motoring from generating) instead of |T|.
    pub signed_torque: bool,
    /// Torque normalisation T_s [N·m].
    pub torque_scale_nm: f64,
    /// Speed normalisation ω_s [rad/s].
    pub speed_scale_radps: f64,
    /// Whether the coefficient was held ≥ 0.
    pub non_negative: bool,
    /// The coefficient's unit.
    pub coefficient_unit: String,
}

/// One region's coefficients and speed range.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelRegion {
    /// `all`, `constant_torque` or `constant_power`.
    pub name: String,
    /// Lowest shaft speed of the region [rad/s] (exclusive above a boundary).
    pub speed_from_radps: f64,
    /// Highest shaft speed of the region [rad/s] (inclusive), `null` for no limit.
    pub speed_to_radps: Option<f64>,
    /// Coefficients by term name, SI.
    pub coefficients: BTreeMap<String, f64>,
}

/// An envelope as two arrays.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelEnvelope {
    /// Shaft speeds [rad/s], increasing.
    pub speed_radps: Vec<f64>,
    /// Maximum torque at each speed [N·m].
    pub max_torque_nm: Vec<f64>,
}

/// The range of the fitted points.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ValidRange {
    /// [lowest, highest] shaft speed [rad/s].
    pub speed_radps: [f64; 2],
    /// [lowest, highest] torque [N·m] (negative generating).
    pub torque_nm: [f64; 2],
}

/// A coefficient's unit for a term (T/T_s)^a·(ω/ω_s)^b: W over (N·m)^a·(rad/s)^b, or W
/// when the term is normalised.
fn coefficient_unit(term: &Term) -> String {
    let power = |e: f64| -> String {
        match e {
            e if (e - 2.0).abs() < 1e-15 => "²".into(),
            e if (e - 3.0).abs() < 1e-15 => "³".into(),
            e if (e - 1.0).abs() < 1e-15 => String::new(),
            e => format!("^{e}"),
        }
    };
    let normalised = (term.torque_scale_nm - 1.0).abs() > 0.0 || (term.speed_scale_radps - 1.0).abs() > 0.0;
    let mut parts = Vec::new();
    if !normalised && !is_zero(term.torque_exponent) {
        parts.push(format!("(N·m){}", power(term.torque_exponent)));
    }
    if !normalised && !is_zero(term.speed_exponent) {
        parts.push(format!("(rad/s){}", power(term.speed_exponent)));
    }
    match parts.len() {
        0 => "W".into(),
        1 => format!("W/{}", parts[0]),
        _ => format!("W/({})", parts.join("·")),
    }
}

impl FitModel {
    /// The model of `fit`, fitted on `points` inside `envelope`; `map` is those points
    /// interpolated (its coverage is recorded; `None` when they cannot be).
    pub fn of(
        fit: &Calibration,
        envelope: &MotorEnvelope,
        points: &[LossPoint],
        map: Option<&LossInterpolator>,
    ) -> Self {
        let quadrants = fit.quadrants.name();
        let shape = &fit.diagnostics.shape;
        let names: Vec<&str> = fit.basis.terms.iter().map(|t| t.name.as_str()).collect();
        let base = fit.base_speed_radps().filter(|_| fit.regions.len() == 2);
        let regions = fit
            .regions
            .iter()
            .enumerate()
            .map(|(i, r)| ModelRegion {
                name: r.region.as_str().to_owned(),
                speed_from_radps: if i == 0 { 0.0 } else { base.unwrap_or(0.0) },
                speed_to_radps: if i == 0 { base } else { None },
                coefficients: names
                    .iter()
                    .map(|n| (*n).to_owned())
                    .zip(r.coefficients.iter().copied())
                    .collect(),
            })
            .collect();
        let range = |f: &dyn Fn(&LossPoint) -> f64| {
            points
                .iter()
                .map(f)
                .fold([f64::INFINITY, f64::NEG_INFINITY], |[lo, hi], x| [lo.min(x), hi.max(x)])
        };
        Self {
            family: fit.basis.name.clone(),
            formula: fit.basis.formula(),
            terms: fit
                .basis
                .terms
                .iter()
                .map(|t| ModelTerm {
                    name: t.name.clone(),
                    torque_exponent: t.torque_exponent,
                    speed_exponent: t.speed_exponent,
                    signed_torque: t.signed_torque,
                    torque_scale_nm: t.torque_scale_nm,
                    speed_scale_radps: t.speed_scale_radps,
                    non_negative: t.non_negative,
                    coefficient_unit: coefficient_unit(t),
                })
                .collect(),
            regions,
            base_speed_radps: base,
            envelope: ModelEnvelope {
                speed_radps: envelope.shaft_speed_radps().to_vec(),
                max_torque_nm: envelope.max_torque_nm().to_vec(),
            },
            valid_range: ValidRange {
                speed_radps: range(&|p| p.shaft_speed_radps),
                torque_nm: range(&|p| p.torque_nm),
            },
            coverage: map.map(LossInterpolator::coverage),
            quadrants: quadrants.to_owned(),
            certified: Some(ModelCertificate {
                shape: shape.shape.name().to_owned(),
                quadrants: shape.quadrants.to_owned(),
                max_speed_radps: shape.max_speed_radps,
                peak_torque_nm: shape.peak_torque_nm,
                grid: shape.grid,
                check_grid: shape.check_grid,
                min_loss_w: shape.min_loss_w.is_finite().then_some(shape.min_loss_w),
                holds: shape.holds,
            }),
            map_winding_temp_c: None,
        }
    }

    /// Check the model as a map is checked: terms (at least one, exponents in 0 to
    /// [`MAX_EXPONENT`], scales above 0), a family evld knows with its terms (or `custom`),
    /// each coefficient finite and within its sign bound (a term held ≥ 0 may not take more
    /// than 1 mW off the loss at the envelope's corner), the loss at the envelope's corners
    /// below [`MAX_LOSS_W`], and a valid envelope. Each error names the key.
    ///
    /// # Errors
    /// The first rule broken, naming the key (`model.regions[0].coefficients.k_t`).
    pub fn validate(&self) -> Result<(), FittedLossesError> {
        let fail = |why: String| Err(FittedLossesError::new(why));
        if self.terms.is_empty() {
            return fail(
                "`model.terms` is empty: a model without terms is no loss model (a lossless motor)".into(),
            );
        }
        for (i, t) in self.terms.iter().enumerate() {
            for (key, e) in [("torque_exponent", t.torque_exponent), ("speed_exponent", t.speed_exponent)] {
                if !(0.0..=MAX_EXPONENT).contains(&e) {
                    return fail(format!(
                        "`model.terms[{i}].{key}` = {e} (term `{}`): exponents lie in 0 to {MAX_EXPONENT}",
                        t.name
                    ));
                }
            }
        }
        let known: Vec<&str> = crate::Family::ALL.iter().map(|f| f.name()).collect();
        if let Some(family) = crate::Family::ALL.into_iter().find(|f| f.name() == self.family) {
            let want: Vec<String> = family.basis(1.0, 1.0, 1.0).terms.into_iter().map(|t| t.name).collect();
            let have: Vec<&str> = self.terms.iter().map(|t| t.name.as_str()).collect();
            if have != want {
                return fail(format!(
                    "`model.family` `{}` has the terms {}, `model.terms` has {}",
                    self.family,
                    want.join(", "),
                    have.join(", ")
                ));
            }
        } else if self.family != "custom" {
            return fail(format!("`model.family` `{}`: one of {}, custom", self.family, known.join(", ")));
        }
        let envelope =
            self.motor_envelope().map_err(|e| FittedLossesError::new(format!("`model.envelope`: {e}")))?;
        let (t_max, w_max) = (envelope.peak_torque_nm(), envelope.max_speed_radps());
        let value = |t: &ModelTerm| {
            let torque = if t.signed_torque { t_max } else { t_max.abs() };
            (torque / t.torque_scale_nm).powf(t.torque_exponent)
                * (w_max / t.speed_scale_radps).powf(t.speed_exponent)
        };
        for (r, region) in self.regions.iter().enumerate() {
            let mut corner_w = 0.0;
            for t in &self.terms {
                let key = format!("`model.regions[{r}].coefficients.{}`", t.name);
                let Some(&c) = region.coefficients.get(&t.name) else { continue };
                if !c.is_finite() {
                    return fail(format!("{key} = {c}: not a finite number"));
                }
                let contribution = c * value(t);
                if t.non_negative && contribution < -1e-3 {
                    return fail(format!(
                        "{key} = {c}: the term is held ≥ 0 (`non_negative`), and this takes {:.3e} W off the loss at the envelope's corner; a fitted model never has it below 0",
                        -contribution
                    ));
                }
                corner_w += contribution.abs();
            }
            if !(corner_w.is_finite() && corner_w < MAX_LOSS_W) {
                return fail(format!(
                    "`model.regions[{r}].coefficients`: the terms reach {corner_w:.3e} W at the envelope's corner ({t_max} N·m, {w_max} rad/s), beyond {MAX_LOSS_W:e} W: not a motor's loss"
                ));
            }
        }
        Ok(())
    }

    /// The model as the loss function the simulation and the exports evaluate; `label`
    /// names it in outputs.
    ///
    /// # Errors
    /// When a region lacks a term's coefficient, or the numbers are not a valid model
    /// ([`FitModel::validate`]).
    pub fn losses(&self, label: impl Into<String>) -> Result<FittedLosses, FittedLossesError> {
        self.validate()?;
        let terms: Vec<Term> = self
            .terms
            .iter()
            .map(|t| Term {
                name: t.name.clone(),
                torque_exponent: t.torque_exponent,
                speed_exponent: t.speed_exponent,
                non_negative: t.non_negative,
                signed_torque: t.signed_torque,
                torque_scale_nm: t.torque_scale_nm,
                speed_scale_radps: t.speed_scale_radps,
            })
            .collect();
        let mut regions = Vec::with_capacity(self.regions.len());
        for region in &self.regions {
            let row =
                terms.iter().map(|t| region.coefficients.get(&t.name).copied()).collect::<Option<Vec<f64>>>();
            let Some(row) = row else {
                return Err(missing(&region.name));
            };
            regions.push(row);
        }
        let basis = LossBasis { name: self.family.clone(), terms };
        let measured = Quadrants::from_name(&self.quadrants).ok_or_else(|| {
            FittedLossesError::new(format!(
                "quadrants `{}`: expected `both`, `motoring` or `generating`",
                self.quadrants
            ))
        })?;
        if let Some(c) = self.coverage.as_ref().filter(|c| !c.is_valid()) {
            return Err(FittedLossesError::new(format!(
                "`coverage` ({}) is not a region: its numbers must be finite and ≥ 0, its speed lines increasing with the lowest torque ≤ the highest",
                match c {
                    PointCoverage::SpeedLines { .. } => "speed_lines",
                    PointCoverage::Hull { .. } => "hull",
                }
            )));
        }
        Ok(FittedLosses::new(basis, regions, self.base_speed_radps, label)?
            .measured_in(measured)
            .with_coverage(self.coverage.clone()))
    }

    /// The model of a motor scaled by `torque_factor` s_T and `speed_factor` s_ω, with the
    /// efficiency kept at corresponding points: L'(T, ω) = s_T·s_ω·L(T/s_T, ω/s_ω). Each term
    /// c·(T/T_s)^a·(ω/ω_s)^b keeps its normalisations and gets c·s_T^(1−a)·s_ω^(1−b); the
    /// envelope, the boundary, the regions' speeds, the valid range and the certificate's
    /// extent scale alike (the certified shape holds: the scaling is a change of variables
    /// with positive factors).
    #[must_use]
    pub fn scaled(&self, torque_factor: f64, speed_factor: f64) -> Self {
        let (s_t, s_w) = (torque_factor, speed_factor);
        let mut model = self.clone();
        for region in &mut model.regions {
            for term in &self.terms {
                if let Some(c) = region.coefficients.get_mut(&term.name) {
                    *c *= s_t.powf(1.0 - term.torque_exponent) * s_w.powf(1.0 - term.speed_exponent);
                }
            }
            region.speed_from_radps *= s_w;
            region.speed_to_radps = region.speed_to_radps.map(|w| w * s_w);
        }
        model.base_speed_radps = self.base_speed_radps.map(|w| w * s_w);
        model.envelope.speed_radps.iter_mut().for_each(|w| *w *= s_w);
        model.envelope.max_torque_nm.iter_mut().for_each(|t| *t *= s_t);
        model.valid_range.speed_radps = self.valid_range.speed_radps.map(|w| w * s_w);
        model.valid_range.torque_nm = self.valid_range.torque_nm.map(|t| t * s_t);
        model.coverage = self.coverage.as_ref().map(|c| c.scaled(s_t, s_w));
        if let Some(c) = &mut model.certified {
            c.max_speed_radps *= s_w;
            c.peak_torque_nm *= s_t;
            c.min_loss_w = c.min_loss_w.map(|l| l * s_t * s_w);
        }
        model
    }

    /// The model at the winding temperature `winding_temp_c` [°C]: every copper term (torque
    /// exponent 2: T², and the field-weakening (T·ω)²) × the winding resistance ratio from the
    /// map's recorded temperature; the model and the ratio.
    ///
    /// # Errors
    /// When the map's winding temperature is not recorded, or a temperature gives a resistance
    /// at or below 0.
    pub fn at_winding_temp(&self, winding_temp_c: f64, alpha_per_k: f64) -> Result<(Self, f64), String> {
        let Some(map_temp_c) = self.map_winding_temp_c else {
            return Err("the fit does not record the winding temperature its map was measured at: calibrate with --map-winding-temp-c θ_map (the datasheet's test temperature) to scale the copper loss".to_owned());
        };
        if !winding_temp_c.is_finite() {
            return Err(format!("--winding-temp-c {winding_temp_c}: must be a finite temperature [°C]"));
        }
        let ratio = winding_resistance_ratio(winding_temp_c, map_temp_c, alpha_per_k);
        if !(ratio.is_finite() && ratio > 0.0) {
            return Err(format!(
                "--winding-temp-c {winding_temp_c}: with the map at {map_temp_c} °C and α = {alpha_per_k} 1/K the resistance ratio is {ratio}, not above 0"
            ));
        }
        let mut model = self.clone();
        for region in &mut model.regions {
            for term in self.terms.iter().filter(|t| (t.torque_exponent - 2.0).abs() < 1e-12) {
                if let Some(c) = region.coefficients.get_mut(&term.name) {
                    *c *= ratio;
                }
            }
        }
        Ok((model, ratio))
    }

    /// The envelope as the simulation's type.
    ///
    /// # Errors
    /// When the arrays are not a valid envelope.
    pub fn motor_envelope(&self) -> Result<MotorEnvelope, evld_sim::SimError> {
        MotorEnvelope::new(self.envelope.speed_radps.clone(), self.envelope.max_torque_nm.clone())
    }
}

/// The error of a region without every term's coefficient.
fn missing(region: &str) -> FittedLossesError {
    FittedLossesError::new(format!("region `{region}` lacks a coefficient of one of the terms"))
}
