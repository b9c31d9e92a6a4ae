//! The independent cross-check of the solver, for tests only (feature `test-support`): the
//! same problem solved by Lawson–Hanson, its objective recomputed on the map.

use super::assembly::{assemble, weight_of};
use super::{FitSettings, Solver, calibrate};
use crate::basis::LossBasis;
use crate::error::FitError;
use crate::regions::region_of;
use crate::sem::LossMap;
use crate::solve::active_set;

/// Σ w_k·(φ_kᵀc − P_loss,k)² over the loss map for coefficients `c` (all regions, basis order).
fn objective_on_map(loss_map: &LossMap, basis: &LossBasis, settings: &FitSettings, c: &[f64]) -> f64 {
    let p = basis.len();
    loss_map
        .points
        .iter()
        .enumerate()
        .map(|(k, pt)| {
            let r = region_of(settings.regions, pt.shaft_speed_radps);
            let residual =
                pt.loss_w - basis.loss_w(&c[r * p..(r + 1) * p], pt.torque_nm, pt.shaft_speed_radps);
            weight_of(settings, k, pt) * residual * residual
        })
        .sum()
}

/// Solve the same calibration problem three ways and return each objective, summed over the
/// map's points: (the settings' solver, clarabel polished on its active set, the independent
/// active-set solver). For tests (feature `test-support`).
pub fn cross_check_objectives(
    loss_map: &LossMap,
    basis: &LossBasis,
    settings: &FitSettings,
) -> Result<(f64, f64, f64), FitError> {
    let calibration = calibrate(loss_map, basis, settings)?;
    let forced = FitSettings { solver: Solver::Clarabel, ..settings.clone() };
    let clarabel = calibrate(loss_map, basis, &forced)?;
    let assembled = assemble(loss_map, basis, settings)?;
    let active = active_set::solve(&assembled.problem)?;
    let c: Vec<f64> = active.x.iter().zip(&assembled.scale).map(|(x, d)| x * d).collect();
    Ok((
        calibration.diagnostics.objective,
        clarabel.diagnostics.objective,
        objective_on_map(loss_map, basis, settings, &c),
    ))
}
