//! An independent solver: Lawson–Hanson active-set non-negative least squares on faer.
//!
//! Equality constraints are imposed by weighting, as in Lawson & Hanson, *Solving Least
//! Squares Problems* (1974), ch. 22: the rows of E are appended to R with a large weight, so
//! the problem stays a plain bound-constrained least squares. Each subproblem is solved by QR.
//! It handles bounds and equalities, not general inequalities (G·x ≥ 0).

use super::problem::{ReducedProblem, Solution};
use crate::error::FitError;
use crate::linalg::equality_constrained_lstsq;
use faer::Mat;

/// Weight of the equality rows relative to R's unit-norm columns.
const EQUALITY_WEIGHT: f64 = 1e7;

/// Solve by Lawson–Hanson NNLS (variables without a bound are always free).
pub fn solve(problem: &ReducedProblem) -> Result<Solution, FitError> {
    if problem.inequalities.nrows() > 0 {
        return Err(FitError::Setup("the active-set solver handles bounds and equalities only".to_owned()));
    }
    let m = problem.unknowns();
    let k = problem.equalities.nrows();
    let rows = problem.r.nrows() + k;
    let a = Mat::from_fn(rows, m, |i, j| {
        if i < problem.r.nrows() {
            problem.r[(i, j)]
        } else {
            EQUALITY_WEIGHT * problem.equalities[(i - problem.r.nrows(), j)]
        }
    });
    let b: Vec<f64> = problem.z.iter().copied().chain(std::iter::repeat_n(0.0, k)).collect();
    let no_equalities = Mat::zeros(0, m);
    let lstsq = |free: &[bool]| {
        let list: Vec<usize> = (0..m).filter(|&j| free[j]).collect();
        equality_constrained_lstsq(&a, &b, &no_equalities, &list).map(|(x, _)| x)
    };
    let gradient = |x: &[f64]| -> Vec<f64> {
        // w = Aᵀ(b − A·x): the negative gradient of ½‖Ax − b‖².
        let residual: Vec<f64> =
            (0..rows).map(|i| b[i] - (0..m).map(|j| a[(i, j)] * x[j]).sum::<f64>()).collect();
        (0..m).map(|j| (0..rows).map(|i| a[(i, j)] * residual[i]).sum()).collect()
    };
    let mut free: Vec<bool> = problem.bounded.iter().map(|bounded| !bounded).collect();
    let mut x = if free.iter().any(|f| *f) { lstsq(&free)? } else { vec![0.0; m] };
    let scale = b.iter().map(|v| v.abs()).fold(0.0, f64::max).max(1e-300);
    // Gradient noise grows with the equality weight (rounding in the weighted rows).
    let tol = scale * (m as f64) * if k > 0 { 1e-12 * EQUALITY_WEIGHT } else { 1e-12 };
    // A variable that enters and is pushed straight back to 0 sits at a degenerate bound
    // (zero multiplier, rounding noise in its gradient): do not let it enter again.
    let mut settled = vec![false; m];
    let mut iterations = 0_u32;
    loop {
        iterations += 1;
        if iterations > 30 * m as u32 + 30 {
            return Err(FitError::Search {
                method: "Lawson–Hanson",
                what: "the bounded least squares",
                detail: "did not converge".to_owned(),
                iterations,
            });
        }
        let w = gradient(&x);
        let entering =
            (0..m).filter(|&j| !free[j] && !settled[j] && w[j] > tol).max_by(|&p, &q| w[p].total_cmp(&w[q]));
        let Some(entering) = entering else { break };
        free[entering] = true;
        let before = problem.objective(&x);
        loop {
            let s = lstsq(&free)?;
            let blocking: Vec<usize> =
                (0..m).filter(|&j| free[j] && problem.bounded[j] && s[j] <= 0.0).collect();
            if blocking.is_empty() {
                x = s;
                break;
            }
            let alpha = blocking
                .iter()
                .map(|&j| if x[j] - s[j] > 0.0 { x[j] / (x[j] - s[j]) } else { 0.0 })
                .fold(1.0, f64::min);
            for j in 0..m {
                x[j] += alpha * (s[j] - x[j]);
            }
            for j in 0..m {
                if free[j] && problem.bounded[j] && x[j] <= 1e-14 * scale {
                    x[j] = 0.0;
                    free[j] = false;
                }
            }
        }
        if !free[entering] && problem.objective(&x) >= before {
            settled[entering] = true;
        }
    }
    let at_bound = (0..m).map(|j| problem.bounded[j] && !free[j]).collect();
    Ok(Solution { objective: problem.objective(&x), x, iterations, at_bound })
}
