//! The convex QP, solved by clarabel. The only module that sees clarabel's P, q, A, b.

use super::problem::{ReducedProblem, Solution};
use crate::error::FitError;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use evld_sim::exact::is_nonzero;

/// Solve the reduced problem with clarabel.
///
/// With x' = x/s (s = ‖z‖, so data and unknowns are O(1)) the QP is
///
/// minimise ½·x'ᵀ(RᵀR)x' − (Rᵀz/s)ᵀx'  subject to  E·x' = 0 (zero cone),
/// x'_j ≥ 0 for bounded j and G·x' ≥ h/s (non-negative cone),
///
/// i.e. P = RᵀR (upper triangle), q = −Rᵀz/s, and A·x' + s_c = b with b = 0 on the
/// equalities and bounds, b = −h/s on the inequalities. R has unit-norm
/// columns, so RᵀR is well scaled; forming it squares R's (small) condition number, which only
/// affects the interior-point iterates: the active-set polish re-solves on R itself.
pub fn solve(problem: &ReducedProblem) -> Result<Solution, FitError> {
    let m = problem.unknowns();
    let k = problem.equalities.nrows();
    let g = problem.inequalities.nrows();
    let bounded: Vec<usize> = (0..m).filter(|&j| problem.bounded[j]).collect();
    let n_vars = m;
    let scale =
        problem.z.iter().map(|v| v * v).sum::<f64>().sqrt().max(problem.rho2.sqrt()).max(f64::MIN_POSITIVE);
    let (mut p_rows, mut p_cols, mut p_vals) = (Vec::new(), Vec::new(), Vec::new());
    let mut q = vec![0.0; m];
    for (j, qj) in q.iter_mut().enumerate() {
        for i in 0..=j {
            let v: f64 = (0..=i.min(j)).map(|l| problem.r[(l, i)] * problem.r[(l, j)]).sum();
            if is_nonzero(v) {
                p_rows.push(i);
                p_cols.push(j);
                p_vals.push(v);
            }
        }
        *qj = -(0..=j).map(|l| problem.r[(l, j)] * problem.z[l]).sum::<f64>() / scale;
    }
    let p = CscMatrix::new_from_triplets(n_vars, n_vars, p_rows, p_cols, p_vals);
    let (mut rows, mut cols, mut vals) = (Vec::new(), Vec::new(), Vec::new());
    let mut b = Vec::with_capacity(k + bounded.len() + g);
    for i in 0..k {
        for j in 0..m {
            let v = problem.equalities[(i, j)];
            if is_nonzero(v) {
                rows.push(i);
                cols.push(j);
                vals.push(v);
            }
        }
        b.push(0.0);
    }
    for (i, &j) in bounded.iter().enumerate() {
        rows.push(k + i);
        cols.push(j);
        vals.push(-1.0);
        b.push(0.0);
    }
    for i in 0..g {
        for j in 0..m {
            let v = problem.inequalities[(i, j)];
            if is_nonzero(v) {
                rows.push(k + bounded.len() + i);
                cols.push(j);
                vals.push(-v);
            }
        }
        b.push(-problem.inequality_rhs[i] / scale);
    }
    let a = CscMatrix::new_from_triplets(b.len(), n_vars, rows, cols, vals);
    let mut cones = Vec::with_capacity(2);
    if k > 0 {
        cones.push(SupportedConeT::ZeroConeT(k));
    }
    if bounded.len() + g > 0 {
        cones.push(SupportedConeT::NonnegativeConeT(bounded.len() + g));
    }
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(200)
        // Clarabel's default accuracy (1e-8) on a unit-scaled problem is enough to identify
        // the active set; the polish on that set then recovers the digits to rounding.
        .tol_gap_abs(1e-9)
        .tol_gap_rel(1e-9)
        .tol_feas(1e-9)
        // The problem is already equilibrated: unit-norm columns, ‖z‖ = 1.
        .equilibrate_enable(false)
        .presolve_enable(false)
        .build()
        .map_err(|e| FitError::Setup(e.to_string()))?;
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings)
        .map_err(|e| FitError::Setup(format!("{e:?}")))?;
    solver.solve();
    let solution = &solver.solution;
    if solution.status != SolverStatus::Solved {
        return Err(FitError::Solver { status: solution.status, iterations: solution.iterations });
    }
    let mut x: Vec<f64> = solution.x[..m].iter().map(|v| v * scale).collect();
    // An interior-point solution meets the bounds only to its tolerance: project values that
    // are negative by less than it onto the bound, and refuse anything worse.
    let xmax = x.iter().map(|v| v.abs()).fold(scale, f64::max);
    for &j in &bounded {
        if x[j] < 0.0 {
            if -x[j] <= 1e-6 * xmax {
                x[j] = 0.0;
            } else {
                return Err(FitError::BoundViolated {
                    coefficient: j,
                    value: x[j],
                    iterations: solution.iterations,
                });
            }
        }
    }
    // A bounded coefficient is at its bound when it is (numerically) zero and its multiplier is positive.
    let mut at_bound = vec![false; m];
    for (i, &j) in bounded.iter().enumerate() {
        let dual = solution.z.get(k + i).copied().unwrap_or(0.0);
        at_bound[j] = x[j] <= 1e-9 * scale && dual > 1e-12;
    }
    Ok(Solution { objective: problem.objective(&x), x, iterations: solution.iterations, at_bound })
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::Mat;

    #[test]
    fn small_problem_with_positive_solution() {
        let problem = ReducedProblem {
            r: Mat::from_fn(3, 3, |i, j| match j.cmp(&i) {
                std::cmp::Ordering::Equal => 1.0,
                std::cmp::Ordering::Greater => 0.5,
                std::cmp::Ordering::Less => 0.0,
            }),
            z: vec![2.0, 1.5, 1.0],
            rho2: 0.0,
            equalities: Mat::zeros(0, 3),
            bounded: vec![true, true, true],
            inequalities: Mat::zeros(0, 3),
            inequality_rhs: Vec::new(),
        };
        let s = solve(&problem).unwrap();
        assert!(s.objective < 1e-12, "{s:?}");
    }
}
