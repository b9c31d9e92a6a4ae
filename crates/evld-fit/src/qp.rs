//! The convex QP, solved by clarabel. The only module that sees clarabel's P, q, A, b.

use crate::error::FitError;
use crate::problem::{ReducedProblem, Solution};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

/// Solve the reduced problem with clarabel.
///
/// Variables v = [x (m), r (m)]. The QP is
///
/// minimise ½·rᵀr  subject to  R·x − r = z  (zero cone),  E·x = 0  (zero cone),
/// x_j ≥ 0 for bounded j and G·x ≥ 0  (non-negative cone),
///
/// i.e. P = [[0, 0], [0, I]], q = 0, and A·v + s = b with s in the cones. Keeping the
/// residual r as a variable, rather than forming RᵀR, avoids squaring the condition number.
pub fn solve(problem: &ReducedProblem) -> Result<Solution, FitError> {
    let m = problem.unknowns();
    let k = problem.equalities.nrows();
    let g = problem.inequalities.nrows();
    let bounded: Vec<usize> = (0..m).filter(|&j| problem.bounded[j]).collect();
    let n_vars = 2 * m;
    // Solve for x' = x/s with s = ‖z‖, so that both the data and the unknowns are O(1)
    // (R already has unit-norm columns): tolerances are then relative.
    let scale =
        problem.z.iter().map(|v| v * v).sum::<f64>().sqrt().max(problem.rho2.sqrt()).max(f64::MIN_POSITIVE);
    let p = CscMatrix::new_from_triplets(
        n_vars,
        n_vars,
        (m..n_vars).collect(),
        (m..n_vars).collect(),
        vec![1.0; m],
    );
    let q = vec![0.0; n_vars];
    let (mut rows, mut cols, mut vals) = (Vec::new(), Vec::new(), Vec::new());
    let mut b = Vec::with_capacity(m + k + bounded.len() + g);
    for i in 0..m {
        for j in i..m {
            let v = problem.r[(i, j)];
            if v.abs() > 0.0 {
                rows.push(i);
                cols.push(j);
                vals.push(v);
            }
        }
        rows.push(i);
        cols.push(m + i);
        vals.push(-1.0);
        b.push(problem.z[i] / scale);
    }
    for i in 0..k {
        for j in 0..m {
            let v = problem.equalities[(i, j)];
            if v.abs() > 0.0 {
                rows.push(m + i);
                cols.push(j);
                vals.push(v);
            }
        }
        b.push(0.0);
    }
    for (i, &j) in bounded.iter().enumerate() {
        rows.push(m + k + i);
        cols.push(j);
        vals.push(-1.0);
        b.push(0.0);
    }
    for i in 0..g {
        for j in 0..m {
            let v = problem.inequalities[(i, j)];
            if v.abs() > 0.0 {
                rows.push(m + k + bounded.len() + i);
                cols.push(j);
                vals.push(-v);
            }
        }
        b.push(0.0);
    }
    let a = CscMatrix::new_from_triplets(b.len(), n_vars, rows, cols, vals);
    let mut cones = vec![SupportedConeT::ZeroConeT(m + k)];
    if bounded.len() + g > 0 {
        cones.push(SupportedConeT::NonnegativeConeT(bounded.len() + g));
    }
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(200)
        // Tight but reachable in double precision on a unit-scaled problem whose optimum may
        // be exactly 0 (exact data); the active-set polish then recovers the last digits.
        .tol_gap_abs(1e-10)
        .tol_gap_rel(1e-10)
        .tol_feas(1e-10)
        .presolve_enable(false)
        .build()
        .map_err(|e| FitError::Setup(e.to_string()))?;
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings)
        .map_err(|e| FitError::Setup(format!("{e:?}")))?;
    solver.solve();
    let solution = &solver.solution;
    if solution.status != SolverStatus::Solved {
        return Err(FitError::Solver {
            status: format!("{:?}", solution.status),
            iterations: solution.iterations,
        });
    }
    let x: Vec<f64> = solution.x[..m].iter().map(|v| v * scale).collect();
    // A bounded coefficient is at its bound when it is (numerically) zero and its multiplier is positive.
    let mut at_bound = vec![false; m];
    for (i, &j) in bounded.iter().enumerate() {
        let dual = solution.z.get(m + k + i).copied().unwrap_or(0.0);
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
        };
        let s = solve(&problem).unwrap();
        assert!(s.objective < 1e-12, "{s:?}");
    }
}
