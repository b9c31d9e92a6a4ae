//! The QP's optimum: a least-squares candidate certified by the KKT conditions, or clarabel
//! polished on its active set.

use super::clarabel_qp;
use super::problem::{ReducedProblem, Solution};
use crate::error::FitError;
use crate::linalg::{affine_constrained_lstsq, equality_constrained_lstsq};
use faer::Mat;

/// The QP's optimum, certified by the KKT conditions, from an active-set iteration that
/// starts by holding the coefficients `held` at their bounds; `None` when the iteration
/// does not certify a solution (then clarabel, or its result, stands).
///
/// Each step solves the least squares under the equalities with the held coefficients at 0.
/// A free bounded coefficient that comes out negative is held; when none does, the
/// multipliers μ_j = (∇f + Eᵀλ)_j of the held ones are computed, and the most negative is
/// released. A point that is primal feasible with every μ_j ≥ 0 (to rounding) is optimal:
/// the QP is convex, so the KKT conditions are sufficient. Problems with general
/// inequalities (G·x ≥ 0), non-unique multipliers, or more than 2m + 2 steps are left to
/// clarabel.
pub(crate) fn certified_from(
    problem: &ReducedProblem,
    mut held: Vec<bool>,
) -> Result<Option<Solution>, FitError> {
    if problem.inequalities.nrows() > 0 {
        return Ok(None);
    }
    let m = problem.unknowns();
    let k = problem.equalities.nrows();
    let tolerance = 1e-9 * problem.z.iter().map(|v| v.abs()).fold(problem.rho2.sqrt(), f64::max).max(1e-300);
    for _ in 0..2 * m + 2 {
        let free: Vec<usize> = (0..m).filter(|&j| !held[j]).collect();
        let (x, lambda) = equality_constrained_lstsq(&problem.r, &problem.z, &problem.equalities, &free)?;
        let negative: Vec<usize> =
            free.iter().copied().filter(|&j| problem.bounded[j] && x[j] < 0.0).collect();
        if !negative.is_empty() {
            for j in negative {
                held[j] = true;
            }
            continue;
        }
        // g = Rᵀ(R·x − z), the gradient of ½‖R·x − z‖²; stationarity g + Eᵀλ must vanish on
        // the free coefficients (else λ is not unique) and is μ on the held ones.
        let residual: Vec<f64> =
            (0..m).map(|i| (0..m).map(|j| problem.r[(i, j)] * x[j]).sum::<f64>() - problem.z[i]).collect();
        let stationarity: Vec<f64> = (0..m)
            .map(|j| {
                (0..m).map(|i| problem.r[(i, j)] * residual[i]).sum::<f64>()
                    + (0..k).map(|i| problem.equalities[(i, j)] * lambda[i]).sum::<f64>()
            })
            .collect();
        if !free.iter().all(|&j| stationarity[j].abs() <= tolerance) {
            return Ok(None);
        }
        let worst = (0..m).filter(|&j| held[j]).min_by(|&a, &b| stationarity[a].total_cmp(&stationarity[b]));
        match worst {
            Some(j) if stationarity[j] < -tolerance => held[j] = false,
            _ => {
                let objective = problem.objective(&x);
                return Ok(Some(Solution { x, objective, iterations: 0, at_bound: held }));
            }
        }
    }
    Ok(None)
}

/// Solve with clarabel and polish the result on its active set.
pub(crate) fn solve_with_clarabel(problem: &ReducedProblem) -> Result<(Solution, bool), FitError> {
    let clarabel = clarabel_qp::solve(problem)?;
    polish(problem, clarabel)
}

/// Re-solve exactly on clarabel's active set: the interior-point solution is accurate to its
/// tolerances (and approaches a degenerate bound only slowly); the least squares under the
/// equalities, with the active bounds at 0 and the active inequalities met as equalities
/// (G_a·x = h_a), is accurate to rounding. The active set is read at a ladder of thresholds;
/// a candidate is kept only if it is feasible and no worse than clarabel's.
pub(crate) fn polish(problem: &ReducedProblem, clarabel: Solution) -> Result<(Solution, bool), FitError> {
    let m = problem.unknowns();
    let k = problem.equalities.nrows();
    let g = problem.inequalities.nrows();
    let xmax = clarabel.x.iter().map(|v| v.abs()).fold(0.0, f64::max).max(1e-300);
    let mut best: Option<Solution> = None;
    for threshold in [1e-3, 1e-5, 1e-7, 1e-9] {
        let at_bound: Vec<bool> =
            (0..m).map(|j| problem.bounded[j] && clarabel.x[j] <= threshold * xmax).collect();
        // Clarabel meets its gap tolerance relative to ‖z‖², which on near-exact data can
        // leave a degenerate bound unidentified: an active-set iteration from its guess,
        // certified by the KKT conditions, settles it exactly.
        if let Some(certified) = certified_from(problem, at_bound.clone())? {
            return Ok((Solution { iterations: clarabel.iterations, ..certified }, true));
        }
        let free: Vec<usize> = (0..m).filter(|&j| !at_bound[j]).collect();
        let active: Vec<usize> =
            (0..g).filter(|&i| problem.slack(i, &clarabel.x) <= threshold * xmax).collect();
        let x = if active.is_empty() {
            equality_constrained_lstsq(&problem.r, &problem.z, &problem.equalities, &free)?.0
        } else {
            let e = Mat::from_fn(k + active.len(), m, |i, j| {
                if i < k { problem.equalities[(i, j)] } else { problem.inequalities[(active[i - k], j)] }
            });
            let rhs: Vec<f64> =
                (0..k).map(|_| 0.0).chain(active.iter().map(|&i| problem.inequality_rhs[i])).collect();
            affine_constrained_lstsq(&problem.r, &problem.z, &e, &rhs, &free)?
        };
        let feasible = (0..m).all(|j| !problem.bounded[j] || x[j] >= 0.0)
            && (0..g).all(|i| problem.slack(i, &x) >= -1e-12 * xmax)
            && (0..k).all(|i| {
                (0..m).map(|j| problem.equalities[(i, j)] * x[j]).sum::<f64>().abs() <= 1e-10 * xmax
            });
        let objective = problem.objective(&x);
        let bound = best.as_ref().map_or(clarabel.objective * (1.0 + 1e-9) + 1e-300, |b| b.objective);
        if feasible && objective <= bound {
            best = Some(Solution { x, objective, iterations: clarabel.iterations, at_bound });
        }
    }
    Ok(best.map_or((clarabel, false), |b| (b, true)))
}
