//! Calibration: assemble the weighted least-squares problem per region, solve it under the
//! bounds and continuity constraints ([`crate::solve`]), and measure the fit.

mod assembly;
#[cfg(any(test, feature = "test-support"))]
mod cross_check;
mod grid;
mod result;
mod settings;
mod statistics;

pub use crate::regions::Regions;
#[cfg(any(test, feature = "test-support"))]
pub use cross_check::cross_check_objectives;
pub use grid::FittedGrid;
pub use result::{Calibration, Diagnostics, FittedPoint, Reduction, RegionFit, SolvePath};
pub use settings::{FitSettings, RegionKind, Solver, Weighting};
pub use statistics::distinct;
pub(crate) use statistics::{distinct_up_to, within_rounding};

use crate::basis::LossBasis;
use crate::error::FitError;
use crate::linalg::{back_substitute, constrained_inverse_gram, null_space};
use crate::sem::LossMap;
use crate::shape::{
    self, FREE_SIGN_MARGIN, GRID_SPEEDS, GRID_TORQUES, MAX_ROUNDS, Requirement, ShapeCertificate, ShapeDomain,
};
use crate::solve::ReducedProblem;
use crate::solve::kkt::{certified_from, solve_with_clarabel};
use crate::stats::student_t_975;
use assembly::{Assembled, assemble, chunked, residual_part};
use faer::Mat;

/// Calibrate `basis` against `loss_map`.
///
/// Minimises Σ w_k·(φ_kᵀc − P_loss,k)² with φ the basis terms at each point, subject to
/// c_j ≥ 0 where the basis says so and, with two regions and continuity, equal losses of
/// both regions along ω = ω_base. The design's columns are scaled to unit norm and the design
/// reduced through its Gram matrix (Householder QR when its condition number exceeds 1e3);
/// the QP is settled by a least-squares candidate the KKT conditions certify, else by
/// clarabel polished on its active set ([`SolvePath`]).
pub fn calibrate(
    loss_map: &LossMap,
    basis: &LossBasis,
    settings: &FitSettings,
) -> Result<Calibration, FitError> {
    calibrate_from(loss_map, basis, settings, &[])
}

/// [`calibrate`], the cutting-plane loop starting from the requirements `warm` (those of a
/// fit of more points under the same settings and shape domain: the fit of a fold starts from
/// the whole map's). The solution is the same to the solver's tolerance: the loop still adds
/// every requirement the solution breaks, and one the solution meets binds nothing.
pub(crate) fn calibrate_from(
    loss_map: &LossMap,
    basis: &LossBasis,
    settings: &FitSettings,
    warm: &[Requirement],
) -> Result<Calibration, FitError> {
    settings.validate(loss_map)?;
    let p = basis.len();
    let Assembled {
        problem,
        scale,
        kinds,
        region_points,
        region_first_loss: shifts,
        max_abs_torque_nm,
        region_rank,
        base_speed,
        reduction,
    } = assemble(loss_map, basis, settings)?;
    let n_regions = kinds.len();
    let m = p * n_regions;
    let k = problem.equalities.nrows();
    let n_regions_m = p * kinds.len();
    let domain = settings.shape_domain.clone().or_else(|| ShapeDomain::of_points(loss_map));
    let largest_loss_w = loss_map.points.iter().map(|pt| pt.loss_w.abs()).fold(0.0, f64::max);
    // A free-signed model keeps a margin above 0 so that rounding cannot reach 0; a physically
    // signed one is ≥ 0 by construction and gets none (its fit is unchanged).
    let free_signed = basis.terms.iter().any(|t| !t.non_negative);
    let margin_w = if free_signed { FREE_SIGN_MARGIN * largest_loss_w } else { 0.0 };
    let tolerance_w = 1e-9 * largest_loss_w.max(f64::MIN_POSITIVE);
    let grid = domain
        .as_ref()
        .map(|d| shape::requirements(settings.shape, d, settings.regions, GRID_SPEEDS, GRID_TORQUES))
        .unwrap_or_default();
    let fails = |req: &Requirement, c: &[f64]| {
        let v = shape::requirement_value(req, basis, settings.regions, c);
        match req {
            Requirement::NonNegative(_) => v < margin_w - tolerance_w,
            Requirement::NonDecreasing { .. } => v < -tolerance_w,
        }
    };
    // The cutting-plane loop: solve, find the requirements the solution breaks on the
    // constraint grid (or, when it meets them all, on the check grid), add them, solve again.
    let mut active: Vec<Requirement> = warm.to_vec();
    let mut rounds = 1;
    let (solution, path, problem, checked) = loop {
        let problem = with_requirements(problem.clone(), &active, basis, settings.regions, &scale, margin_w);
        let certified = match settings.solver {
            Solver::Auto => certified_from(&problem, vec![false; n_regions_m])?,
            Solver::Clarabel => None,
        };
        let (solution, path) = if let Some(solution) = certified {
            (solution, SolvePath::KktCertified)
        } else {
            let (solution, polished) = solve_with_clarabel(&problem)?;
            let iterations = solution.iterations;
            (solution, SolvePath::Clarabel { iterations, polished })
        };
        let c: Vec<f64> = solution.x.iter().zip(&scale).map(|(x, d)| x * d).collect();
        let mut broken: Vec<Requirement> = grid.iter().filter(|r| fails(r, &c)).copied().collect();
        // The check grid's verdict on this solution, kept for the certificate when it is final.
        let mut checked = None;
        if broken.is_empty()
            && let Some(d) = &domain
        {
            let (measured, failing) =
                shape::check(settings.shape, d, basis, settings.regions, &c, tolerance_w, margin_w);
            broken.clone_from(&failing);
            checked = Some((measured, failing));
        }
        broken.retain(|r| !active.contains(r));
        if broken.is_empty() || rounds == MAX_ROUNDS {
            break (solution, path, problem, checked);
        }
        active.extend(broken);
        rounds += 1;
    };
    // Unconstrained cross-check per region (no bounds, no continuity): R_block·x = z_block.
    let mut unconstrained = vec![0.0; m];
    for ri in 0..n_regions {
        let block = Mat::from_fn(p, p, |i, j| problem.r[(ri * p + i, ri * p + j)]);
        let x = back_substitute(&block, &problem.z[ri * p..(ri + 1) * p]);
        for j in 0..p {
            unconstrained[ri * p + j] = x[j] * scale[ri * p + j];
        }
    }
    let coefficients: Vec<f64> = solution.x.iter().zip(&scale).map(|(x, d)| x * d).collect();
    if let Some(bad) = coefficients.iter().find(|c| !c.is_finite()) {
        return Err(FitError::NonFiniteSolution(format!("{bad}")));
    }

    // Residuals, efficiencies and the region statistics, in one pass over the points.
    let parts = chunked(loss_map.points.len(), |start, end| {
        residual_part(loss_map, (start, end), basis, settings, &coefficients, &shifts)
    });
    let mut acc = parts[0].clone();
    for part in &parts[1..] {
        for (a, b) in acc.iter_mut().zip(part) {
            a.merge(b);
        }
    }
    // The objective summed from the points themselves (the reduced problem's constant ρ² is
    // only accurate to rounding of ‖√W·y‖²).
    let objective: f64 = acc.iter().map(|a| a.weighted_residual_sq).sum();

    // Covariance of the free coefficients, σ²·N(NᵀRᵀRN)⁻¹Nᵀ in scaled space.
    // Shape constraints active at the solution hold the coefficients like equalities.
    let free: Vec<usize> = (0..m).filter(|&j| !solution.at_bound[j]).collect();
    let xmax = solution.x.iter().map(|v| v.abs()).fold(0.0, f64::max).max(f64::MIN_POSITIVE);
    let binding: Vec<usize> =
        (0..problem.inequalities.nrows()).filter(|&i| problem.slack(i, &solution.x) <= 1e-9 * xmax).collect();
    let e_free = Mat::from_fn(k + binding.len(), free.len(), |i, j| {
        if i < k { problem.equalities[(i, free[j])] } else { problem.inequalities[(binding[i - k], free[j])] }
    });
    let null = null_space(&e_free)?;
    let r_free = Mat::from_fn(m, free.len(), |i, j| problem.r[(i, free[j])]);
    let inverse = constrained_inverse_gram(&r_free, &null)?;
    let n_total: usize = region_points.iter().sum();
    let dof = n_total.saturating_sub(null.ncols());
    let sigma2 = if dof > 0 { objective / dof as f64 } else { f64::NAN };
    let t = student_t_975(dof);
    let mut ci = vec![None; m];
    if let Some(inv) = inverse {
        for (a, &j) in free.iter().enumerate() {
            let var = sigma2 * inv[(a, a)] * scale[j] * scale[j];
            ci[j] = Some(t * var.max(0.0).sqrt());
        }
    }

    let mut regions = Vec::with_capacity(n_regions);
    for (ri, kind) in kinds.iter().enumerate() {
        let a = &acc[ri];
        let n = a.count as f64;
        let (rk, cond) = region_rank[ri];
        regions.push(RegionFit {
            region: *kind,
            points: a.count,
            coefficients: coefficients[ri * p..(ri + 1) * p].to_vec(),
            ci95: ci[ri * p..(ri + 1) * p].to_vec(),
            at_bound: solution.at_bound[ri * p..(ri + 1) * p].to_vec(),
            unconstrained: unconstrained[ri * p..(ri + 1) * p].to_vec(),
            rank: rk,
            condition_number: cond,
            rmse_w: (a.residual_sq / n).sqrt(),
            r_squared: a.r_squared(),
            max_abs_residual_w: a.residual_max,
            efficiency_rmse_pct_points: (a.efficiency_sq / n).sqrt(),
            efficiency_max_abs_error_pct_points: a.efficiency_max,
        });
    }
    let certificate = match &domain {
        Some(d) => {
            let (measured, failing) = checked.unwrap_or_else(|| {
                shape::check(settings.shape, d, basis, settings.regions, &coefficients, tolerance_w, margin_w)
            });
            let refined = |n: usize| (n - 1) * shape::CHECK_REFINEMENT + 1;
            ShapeCertificate {
                shape: settings.shape,
                quadrants: d.quadrants(),
                max_speed_radps: d.envelope().max_speed_radps(),
                peak_torque_nm: d.envelope().peak_torque_nm(),
                grid: [GRID_SPEEDS, GRID_TORQUES],
                check_grid: [refined(GRID_SPEEDS), refined(GRID_TORQUES)],
                min_loss_w: measured.min_loss_w,
                min_loss_at: measured.min_loss_at,
                max_fall_in_torque_w: measured.max_fall_in_torque_w,
                max_fall_in_speed_w: measured.max_fall_in_speed_w,
                active_constraints: binding.len(),
                rounds,
                holds: failing.is_empty(),
            }
        }
        None => ShapeCertificate::none(settings.shape),
    };
    // Continuity gap along ω = ω_base over the map's torque range (101 torques).
    let continuity_max_gap_w = base_speed.map(|wb| {
        let t_max = max_abs_torque_nm;
        (0..=100)
            .map(|i| {
                let t = t_max * f64::from(i) / 100.0;
                (basis.loss_w(&coefficients[..p], t, wb) - basis.loss_w(&coefficients[p..], t, wb)).abs()
            })
            .fold(0.0, f64::max)
    });
    Ok(Calibration {
        basis: basis.clone(),
        regions_setting: settings.regions,
        weighting: settings.weighting_name(),
        regions,
        quadrants: loss_map.quadrants(),
        diagnostics: Diagnostics {
            path,
            objective,
            reduction,
            continuity_constraints: k,
            continuity_max_gap_w,
            shape: certificate,
            active_requirements: active,
        },
    })
}

/// `problem` with one inequality row per requirement: g̃·x ≥ h̃, the requirement's row in
/// the scaled coefficients x (c = scale ⊙ x) divided by its norm, h̃ the margin (for a loss
/// ≥ 0) divided by the same norm.
fn with_requirements(
    mut problem: ReducedProblem,
    requirements: &[Requirement],
    basis: &LossBasis,
    regions: Regions,
    scale: &[f64],
    margin_w: f64,
) -> ReducedProblem {
    let m = problem.unknowns();
    let mut rows = Vec::with_capacity(requirements.len());
    let mut rhs = Vec::with_capacity(requirements.len());
    for req in requirements {
        let row: Vec<f64> =
            shape::requirement_row(req, basis, regions).iter().zip(scale).map(|(g, d)| g * d).collect();
        let norm = row.iter().map(|v| v * v).sum::<f64>().sqrt();
        if norm.is_finite() && norm > 0.0 {
            rows.push(row.iter().map(|v| v / norm).collect::<Vec<f64>>());
            rhs.push(if matches!(req, Requirement::NonNegative(_)) { margin_w / norm } else { 0.0 });
        }
    }
    problem.inequalities = Mat::from_fn(rows.len(), m, |i, j| rows[i][j]);
    problem.inequality_rhs = rhs;
    problem
}
