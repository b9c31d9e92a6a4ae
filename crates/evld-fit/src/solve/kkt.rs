//! The QP's optimum: a least-squares candidate certified by the KKT conditions, or clarabel
//! (with constraint generation), polished on its active set.

use super::clarabel_qp;
use super::problem::{ReducedProblem, Solution};
use crate::error::FitError;
use crate::linalg::equality_constrained_lstsq;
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

/// Solve with clarabel and polish; for problems with inequalities (loss ≥ 0 at many points),
/// by constraint generation: solve with the constraints violated so far, add the ones the
/// solution violates, repeat. When no constraint is violated, the solution of the relaxed
/// problem is feasible for the full one and therefore optimal for it; most calibrations need
/// no inequality at all, and then the QP stays small.
pub(crate) fn solve_with_constraint_generation(
    problem: &ReducedProblem,
) -> Result<(Solution, bool), FitError> {
    let g = problem.inequalities.nrows();
    if g == 0 {
        let clarabel = clarabel_qp::solve(problem)?;
        return polish(problem, clarabel);
    }
    let m = problem.unknowns();
    let mut active: Vec<usize> = Vec::new();
    for _ in 0..20 {
        let sub = ReducedProblem {
            inequalities: Mat::from_fn(active.len(), m, |i, j| problem.inequalities[(active[i], j)]),
            ..problem.clone()
        };
        let clarabel = clarabel_qp::solve(&sub)?;
        let (solution, polished) = polish(&sub, clarabel)?;
        let xmax = solution.x.iter().map(|v| v.abs()).fold(0.0, f64::max).max(f64::MIN_POSITIVE);
        let violated: Vec<usize> = (0..g)
            .filter(|i| !active.contains(i))
            .filter(|&i| {
                (0..m).map(|j| problem.inequalities[(i, j)] * solution.x[j]).sum::<f64>() < -1e-9 * xmax
            })
            .collect();
        if violated.is_empty() {
            return Ok((solution, polished));
        }
        active.extend(violated);
    }
    let clarabel = clarabel_qp::solve(problem)?;
    polish(problem, clarabel)
}

/// Re-solve exactly on clarabel's active set: the interior-point solution is accurate to its
/// tolerances (and approaches a degenerate bound only slowly); the equality-constrained least
/// squares on the same active set is accurate to rounding. The active set is read at a ladder
/// of thresholds; a candidate is kept only if it is feasible and no worse than clarabel's.
pub(crate) fn polish(problem: &ReducedProblem, clarabel: Solution) -> Result<(Solution, bool), FitError> {
    let m = problem.unknowns();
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
        let (x, _) = equality_constrained_lstsq(&problem.r, &problem.z, &problem.equalities, &free)?;
        let feasible = (0..m).all(|j| !problem.bounded[j] || x[j] >= 0.0)
            && (0..problem.inequalities.nrows())
                .all(|i| (0..m).map(|j| problem.inequalities[(i, j)] * x[j]).sum::<f64>() >= -1e-12 * xmax);
        let objective = problem.objective(&x);
        let bound = best.as_ref().map_or(clarabel.objective * (1.0 + 1e-9) + 1e-300, |b| b.objective);
        if feasible && objective <= bound {
            best = Some(Solution { x, objective, iterations: clarabel.iterations, at_bound });
        }
    }
    Ok(best.map_or((clarabel, false), |b| (b, true)))
}
