//! What a calibration is asked to do: regions, weights, the solver path, and their checks.

use crate::error::FitError;
use crate::regions::Regions;
use crate::sem::LossMap;
use crate::shape::{Shape, ShapeDomain};
use serde::{Deserialize, Serialize};

/// How map points are weighted.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Weighting {
    /// Every point counts alike: minimise the loss error in W.
    Uniform,
    /// w = 1/P_loss²: every point's relative loss error counts alike.
    Relative,
    /// w = (∂η/∂P_loss)²: P/(P + L)² motoring, 1/|P| generating, squared, so that the
    /// objective is the sum of squared efficiency errors to first order.
    Efficiency,
    /// Weights given per loss point (e.g. cycle dwell from [`crate::cycle_dwell_weights`]).
    Cycle(Vec<f64>),
}

impl Weighting {
    /// Short name for reports.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Uniform => "uniform",
            Self::Relative => "relative",
            Self::Efficiency => "efficiency",
            Self::Cycle(_) => "cycle",
        }
    }
}

/// Which region a point or coefficient set belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RegionKind {
    /// The whole map (one region).
    All,
    /// ω ≤ ω_base.
    ConstantTorque,
    /// ω > ω_base.
    ConstantPower,
}

impl RegionKind {
    /// The name used in fit.json.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::All => "all",
            Self::ConstantTorque => "constant_torque",
            Self::ConstantPower => "constant_power",
        }
    }
}

/// Settings of one calibration.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FitSettings {
    /// One or two regions.
    pub regions: Regions,
    /// Point weighting.
    pub weighting: Weighting,
    /// What the fitted loss must be on [`FitSettings::shape_domain`] (default: ≥ 0 and
    /// non-decreasing in |T| and ω, see [`crate::shape`]).
    pub shape: Shape,
    /// Where the shape is required: the motor's envelope in the quadrants the model will be
    /// used in; `None`: the box of the map's points, both quadrants.
    pub shape_domain: Option<ShapeDomain>,
    /// How the QP is solved.
    pub solver: Solver,
    /// A weight of each map point (indexed by [`crate::LossPoint::map_index`]) that multiplies
    /// the weighting's: how much of the map a point stands for, e.g. the length of the
    /// digitized contour around it (`evld_io`'s WebPlotDigitizer reader). `None`: 1 each.
    pub point_weights: Option<Vec<f64>>,
}

/// How the calibration QP is solved.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Solver {
    /// First the least-squares solution on the equalities, then on the bounds it violates;
    /// a candidate that meets the KKT conditions (primal and dual feasible) is the QP's
    /// optimum and is returned; otherwise clarabel solves the QP. The default.
    #[default]
    Auto,
    /// Always clarabel (then polished on its active set).
    Clarabel,
}

impl Default for FitSettings {
    fn default() -> Self {
        Self {
            regions: Regions::One,
            weighting: Weighting::Efficiency,
            shape: Shape::default(),
            shape_domain: None,
            solver: Solver::Auto,
            point_weights: None,
        }
    }
}

impl FitSettings {
    /// The weighting's short name for reports, `× point weight` added when the map's points
    /// carry their own.
    pub fn weighting_name(&self) -> &'static str {
        match (&self.weighting, self.point_weights.is_some()) {
            (w, false) => w.name(),
            (Weighting::Uniform, true) => "uniform × point weight",
            (Weighting::Relative, true) => "relative × point weight",
            (Weighting::Efficiency, true) => "efficiency × point weight",
            (Weighting::Cycle(_), true) => "cycle × point weight",
        }
    }

    /// Check the settings against a loss map.
    pub fn validate(&self, loss_map: &LossMap) -> Result<(), FitError> {
        if let Regions::Two { base_speed_radps, .. } = self.regions
            && !(base_speed_radps.is_finite() && base_speed_radps > 0.0)
        {
            return Err(FitError::BadSetting {
                name: "base_speed",
                value: base_speed_radps,
                rule: "must be a finite speed above 0",
            });
        }
        if let Weighting::Cycle(w) = &self.weighting {
            check_weights(
                w,
                loss_map.points.len(),
                ("cycle weights", "cycle weight"),
                "need one weight per loss-map point",
            )?;
        }
        if let Some(weights) = &self.point_weights {
            let needed = loss_map.points.iter().map(|p| p.map_index + 1).max().unwrap_or(0);
            check_weights(
                weights,
                needed,
                ("point weights", "point weight"),
                "need one weight per map point",
            )?;
        }
        Ok(())
    }
}

/// One weight per point (`count` of them, or at least that many when indexed by map point:
/// `rule` says which), each finite and ≥ 0; `names`: the setting and one of its values.
fn check_weights(
    weights: &[f64],
    count: usize,
    (setting, value): (&'static str, &'static str),
    rule: &'static str,
) -> Result<(), FitError> {
    let indexed_by_map = rule.ends_with("per map point");
    if (indexed_by_map && weights.len() < count) || (!indexed_by_map && weights.len() != count) {
        return Err(FitError::BadSetting { name: setting, value: weights.len() as f64, rule });
    }
    if let Some(&bad) = weights.iter().find(|v| !(v.is_finite() && **v >= 0.0)) {
        return Err(FitError::BadSetting { name: value, value: bad, rule: "must be finite and ≥ 0" });
    }
    Ok(())
}
