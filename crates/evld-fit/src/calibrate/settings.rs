//! What a calibration is asked to do: regions, weights, the solver path, and their checks.

use crate::error::FitError;
use crate::sem::LossMap;
use serde::{Deserialize, Serialize};

/// One loss model for the whole map, or one per region.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Regions {
    /// One set of coefficients.
    One,
    /// Constant-torque (ω ≤ ω_base) and constant-power (ω > ω_base) regions, fitted as one
    /// problem.
    Two {
        /// Boundary ω_base [rad/s].
        base_speed_radps: f64,
        /// Make both regions' losses equal along ω = ω_base for every torque.
        continuity: bool,
    },
}

/// How map points are weighted.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Weighting {
    /// Every point counts alike: minimise the loss error in W.
    Uniform,
    /// w = 1/P_loss²: every point's relative loss error counts alike.
    Relative,
    /// Weights given per loss point (e.g. cycle dwell from [`crate::cycle_dwell_weights`]).
    Cycle(Vec<f64>),
}

impl Weighting {
    /// Short name for reports.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Uniform => "uniform",
            Self::Relative => "relative",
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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitSettings {
    /// One or two regions.
    pub regions: Regions,
    /// Point weighting.
    pub weighting: Weighting,
    /// Extra (torque [N·m], speed [rad/s]) points where a free-sign basis must give a loss
    /// ≥ 0, besides the map's own points (typically a grid inside the envelope).
    #[serde(default)]
    pub positivity_points: Vec<(f64, f64)>,
    /// How the QP is solved.
    #[serde(default)]
    pub solver: Solver,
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
            weighting: Weighting::Uniform,
            positivity_points: Vec::new(),
            solver: Solver::Auto,
        }
    }
}

impl FitSettings {
    /// Check the settings against a loss map.
    pub fn validate(&self, loss_map: &LossMap) -> Result<(), FitError> {
        if let Regions::Two { base_speed_radps, .. } = self.regions {
            if !(base_speed_radps.is_finite() && base_speed_radps > 0.0) {
                return Err(FitError::BadSetting {
                    name: "base_speed",
                    value: base_speed_radps,
                    rule: "must be a finite speed above 0",
                });
            }
        }
        if let Weighting::Cycle(w) = &self.weighting {
            if w.len() != loss_map.points.len() {
                return Err(FitError::BadSetting {
                    name: "cycle weights",
                    value: w.len() as f64,
                    rule: "need one weight per loss-map point",
                });
            }
            if let Some(&bad) = w.iter().find(|v| !(v.is_finite() && **v >= 0.0)) {
                return Err(FitError::BadSetting {
                    name: "cycle weight",
                    value: bad,
                    rule: "must be finite and ≥ 0",
                });
            }
        }
        Ok(())
    }
}
