//! What a calibration gives: the fit of each region, its points, the diagnostics.

use super::settings::RegionKind;
use crate::basis::LossBasis;
use crate::regions::Regions;
use crate::sem::Quadrants;
use crate::sem::{LossPoint, efficiency_from_loss};
use crate::shape::ShapeCertificate;
use serde::Serialize;

/// The fit of one region.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RegionFit {
    /// Which region.
    pub region: RegionKind,
    /// Points in the region.
    pub points: usize,
    /// Fitted coefficients, in basis order (SI: W, W/(N·m)², ...).
    pub coefficients: Vec<f64>,
    /// Half-width of the 95 % confidence interval; `None` for coefficients held at a bound.
    pub ci95: Vec<Option<f64>>,
    /// Whether each coefficient is held at its bound (0).
    pub at_bound: Vec<bool>,
    /// Unconstrained least-squares solution (faer QR), the cross-check.
    pub unconstrained: Vec<f64>,
    /// Rank of the scaled design.
    pub rank: usize,
    /// Condition number of the scaled design (σ_max/σ_min).
    pub condition_number: f64,
    /// Root-mean-square loss residual [W].
    pub rmse_w: f64,
    /// Coefficient of determination of the loss.
    pub r_squared: f64,
    /// Largest |residual| [W].
    pub max_abs_residual_w: f64,
    /// RMS of fitted − map efficiency [percentage points].
    pub efficiency_rmse_pct_points: f64,
    /// Largest |fitted − map efficiency| [percentage points].
    pub efficiency_max_abs_error_pct_points: f64,
}

/// The fit at one loss-map point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FittedPoint {
    /// Region of the point.
    pub region: RegionKind,
    /// Fitted loss [W].
    pub fitted_loss_w: f64,
    /// The loss error, fitted − SEM [W]: one sign everywhere (files and figures), fitted −
    /// measured.
    pub fitted_minus_sem_w: f64,
    /// Efficiency of the fitted loss at the point's power [fraction].
    pub fitted_efficiency_frac: f64,
}

/// Which path found the QP's solution.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SolvePath {
    /// A least-squares candidate that meets the KKT conditions, so clarabel had nothing to add.
    KktCertified,
    /// Clarabel, with its iterations, and whether its solution was polished on its active set.
    Clarabel {
        /// Interior-point iterations.
        iterations: u32,
        /// Polished on the active set.
        polished: bool,
    },
}

impl SolvePath {
    /// `kkt_certified` or `clarabel` (fit.json's `solver`).
    pub fn name(self) -> &'static str {
        match self {
            Self::KktCertified => "kkt_certified",
            Self::Clarabel { .. } => "clarabel",
        }
    }

    /// Clarabel's iterations (0 when clarabel was not needed).
    pub fn iterations(self) -> u32 {
        match self {
            Self::KktCertified => 0,
            Self::Clarabel { iterations, .. } => iterations,
        }
    }

    /// Whether a clarabel solution was polished on its active set.
    pub fn polished(self) -> bool {
        matches!(self, Self::Clarabel { polished: true, .. })
    }
}

impl Serialize for SolvePath {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(self.name())
    }
}

/// How the weighted design was reduced to the triangular problem.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Reduction {
    /// Through its Gram matrix in one pass (a scaled condition number ≤ 1e3).
    Gram,
    /// By Householder QR (an ill-conditioned design).
    Qr,
}

impl Reduction {
    /// `gram` or `qr` (fit.json's `reduction`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Gram => "gram",
            Self::Qr => "qr",
        }
    }
}

/// Solver-level diagnostics.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Diagnostics {
    /// Which path found the solution.
    pub path: SolvePath,
    /// Weighted sum of squared residuals at the solution, summed over the points [W²].
    pub objective: f64,
    /// How the design was reduced.
    pub reduction: Reduction,
    /// Continuity equalities imposed.
    pub continuity_constraints: usize,
    /// Largest continuity violation at ω_base over the map's torques [W].
    pub continuity_max_gap_w: Option<f64>,
    /// What the shape constraints certified ([`crate::shape`]).
    pub shape: ShapeCertificate,
    /// The shape requirements the cutting-plane loop made constraints, in the order added:
    /// a fit of a subset of the points under the same domain starts from them
    /// ([`crate::select`]'s folds), which changes its solution only to the solver's tolerance.
    #[serde(skip)]
    pub(crate) active_requirements: Vec<crate::shape::Requirement>,
}

/// A calibrated loss model.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Calibration {
    /// The model family.
    pub basis: LossBasis,
    /// Settings used (cycle weights summarised by name).
    pub regions_setting: Regions,
    /// Weighting used.
    pub weighting: &'static str,
    /// The fit per region.
    pub regions: Vec<RegionFit>,
    /// The quadrants of the points fitted: a model of one quadrant's points says nothing
    /// measured about the other.
    pub quadrants: Quadrants,
    /// Solver diagnostics.
    pub diagnostics: Diagnostics,
}

impl Calibration {
    /// The efficiency error over every point, the regions pooled: (RMSE, largest magnitude)
    /// [pp] — the regions' own figures weighted by their points, as one fit of the map.
    pub fn pooled_efficiency_error_pct_points(&self) -> (f64, f64) {
        let n: usize = self.regions.iter().map(|r| r.points).sum();
        let sq: f64 =
            self.regions.iter().map(|r| r.efficiency_rmse_pct_points.powi(2) * r.points as f64).sum();
        let max = self.regions.iter().map(|r| r.efficiency_max_abs_error_pct_points).fold(0.0, f64::max);
        ((sq / n.max(1) as f64).sqrt(), max)
    }

    /// Base speed when fitted with two regions [rad/s].
    pub fn base_speed_radps(&self) -> Option<f64> {
        match self.regions_setting {
            Regions::One => None,
            Regions::Two { base_speed_radps, .. } => Some(base_speed_radps),
        }
    }

    /// The region fit that applies at `shaft_speed_radps`.
    pub fn region_at(&self, shaft_speed_radps: f64) -> &RegionFit {
        let index = match self.regions_setting {
            Regions::Two { base_speed_radps, .. } if shaft_speed_radps > base_speed_radps => 1,
            _ => 0,
        };
        &self.regions[index.min(self.regions.len() - 1)]
    }

    /// Each term's part of the fitted loss at (T, ω) [W], in the basis's order (they sum
    /// to [`Calibration::loss_w`]).
    pub fn term_losses_w(&self, torque_nm: f64, shaft_speed_radps: f64) -> Vec<f64> {
        let coefficients = &self.region_at(shaft_speed_radps).coefficients;
        self.basis
            .terms
            .iter()
            .zip(coefficients)
            .map(|(t, c)| c * t.value(torque_nm, shaft_speed_radps))
            .collect()
    }

    /// Fitted loss at (T, ω) [W].
    pub fn loss_w(&self, torque_nm: f64, shaft_speed_radps: f64) -> f64 {
        self.basis.loss_w(&self.region_at(shaft_speed_radps).coefficients, torque_nm, shaft_speed_radps)
    }

    /// The fit at one point of the loss map (computed on demand: a million-point map keeps
    /// no second per-point table).
    pub fn fitted_point(&self, point: &LossPoint) -> FittedPoint {
        let region = self.region_at(point.shaft_speed_radps);
        let fitted_loss_w = self.basis.loss_w(&region.coefficients, point.torque_nm, point.shaft_speed_radps);
        FittedPoint {
            region: region.region,
            fitted_loss_w,
            fitted_minus_sem_w: fitted_loss_w - point.loss_w,
            fitted_efficiency_frac: efficiency_from_loss(point.mechanical_power_w, fitted_loss_w),
        }
    }
}
