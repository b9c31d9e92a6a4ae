//! # evld-fit — motor loss-model calibration by constrained least squares
//!
//! From an efficiency map (ω, T, η) the single-efficiency-measurement (SEM) loss map is
//! P_mech = T·ω and
//!
//! P_loss = P_mech·(1/η − 1) motoring (T > 0),  P_loss = |P_mech|·(1 − η) generating (T < 0).
//!
//! The loss model is a list of basis terms ([`LossBasis`]); the thesis's is
//! P_loss = P_base + K_T·T² + K_I·ω^i + K_W·ω³ (i = 1). The calibration minimises
//! Σ_k w_k·(φ_kᵀc − P_loss,k)² subject to c ≥ 0 and, for two regions split at ω_base, the
//! continuity equalities that make both regions' losses agree along ω = ω_base. The weighted
//! design, its columns scaled to unit norm, is reduced through its Gram matrix in blocks of points
//! (by Householder QR on faer when its condition number exceeds 1e3); the QP is settled by a
//! least-squares candidate that the KKT conditions certify, else by clarabel polished on its
//! active set. An independent Lawson–Hanson active-set solver cross-checks it in the tests.
//!
//! ```
//! use evld_fit::*;
//! use evld_sim::{EfficiencyMap, MapPoint};
//! let mut points = Vec::new();
//! for n in 1..=10 {
//!     for l in 1..=10 {
//!         let (w, t) = (f64::from(n) * 100.0, f64::from(l) * 8.0);
//!         let loss = 300.0 + 0.35 * t * t + 1.5 * w;
//!         points.push(MapPoint { shaft_speed_radps: w, torque_nm: t, efficiency_frac: t * w / (t * w + loss) });
//!     }
//! }
//! let loss_map = LossMap::from_map(&EfficiencyMap::new(points).unwrap(), Quadrants::Both);
//! let fit = calibrate(&loss_map, &LossBasis::thesis(1.0), &FitSettings::default()).unwrap();
//! let c = &fit.regions[0].coefficients;
//! assert!((c[0] - 300.0).abs() < 1e-6 && (c[1] - 0.35).abs() < 1e-12 && (c[2] - 1.5).abs() < 1e-10);
//! ```
#![warn(missing_docs)]
#![deny(clippy::float_cmp)]
#![forbid(unsafe_code)]
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used))]

mod basis;
mod calibrate;
pub mod caveats;
mod coverage;
mod cycle_check;
mod design;
mod dwell;
mod error;
mod exponent;
pub mod fit_model;
mod fitted;
mod interpolate;
mod linalg;
mod regions;
mod select;
mod sem;
pub mod shape;
mod solve;
mod stats;
mod strategy;

pub use basis::{Family, LossBasis, Term};
#[cfg(any(test, feature = "test-support"))]
pub use calibrate::cross_check_objectives;
pub use calibrate::{
    Calibration, Diagnostics, FitSettings, FittedGrid, FittedPoint, Reduction, RegionFit, RegionKind,
    SolvePath, Solver, Weighting, calibrate, distinct,
};
pub use caveats::{
    Caveat, CaveatKind, MAX_CYCLE_DEVIATION, MAX_EFFICIENCY_ERROR_PCT_POINTS, MAX_EFFICIENCY_RMSE_PCT_POINTS,
    Standing, caveats, cycle_check_caveat,
};
pub use coverage::PointCoverage;
pub use cycle_check::{
    CycleEnergyCheck, CycleRun, MAX_CHECK_DISTANCE_ERROR, MAX_CHECK_RMS_ERROR_MPS, cycle_energy_check,
};
pub use dwell::cycle_dwell_weights;
pub use error::FitError;
pub use exponent::{fit_base_speed, fit_iron_exponent};
pub use fit_model::{COPPER_TEMP_COEFFICIENT_PER_K, FIT_SCHEMA_VERSION, FitModel, winding_resistance_ratio};
pub use fitted::{FittedLosses, FittedLossesError, InterpolatedLosses};
pub use interpolate::LossInterpolator;
pub use regions::Regions;
pub use select::{Candidate, CandidateScore, SelectionSettings, select};
pub use sem::{LeftOut, LossMap, LossPoint, Quadrants, efficiency_from_loss, sem_loss_w};
pub use shape::{Shape, ShapeCertificate, ShapeDomain};
pub use solve::inequality_constrained_lstsq;
pub use stats::student_t_975;
pub use strategy::auto_candidates;
