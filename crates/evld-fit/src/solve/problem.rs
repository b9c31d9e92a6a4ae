//! The reduced, scaled least-squares problem both solvers work on.

use faer::Mat;

/// minimise ‖R·x − z‖² + ρ²  subject to  E·x = 0,  x_j ≥ 0 (j bounded),  G·x ≥ h.
///
/// x are the *scaled* coefficients: c_j = d_j·x_j with d_j = 1/‖column j of √W·Φ‖, so every
/// column of R has unit norm and the solver sees a well-scaled problem.
#[derive(Debug, Clone)]
pub struct ReducedProblem {
    /// Upper-triangular factor, m×m.
    pub r: Mat<f64>,
    /// Qᵀ·√W·y, length m.
    pub z: Vec<f64>,
    /// Residual the model can never explain, ρ² = ‖√W·y‖² − ‖z‖² [W²].
    pub rho2: f64,
    /// Homogeneous equality constraints, k×m.
    pub equalities: Mat<f64>,
    /// Which coefficients must be ≥ 0.
    pub bounded: Vec<bool>,
    /// Inequality constraints G·x ≥ h, g×m (may have no rows).
    pub inequalities: Mat<f64>,
    /// Their right-hand sides h, length g.
    pub inequality_rhs: Vec<f64>,
}

impl ReducedProblem {
    /// Number of unknowns.
    pub fn unknowns(&self) -> usize {
        self.r.ncols()
    }

    /// The slack (G·x − h)_i of inequality `i` at `x` (≥ 0 when met).
    pub fn slack(&self, i: usize, x: &[f64]) -> f64 {
        (0..self.unknowns()).map(|j| self.inequalities[(i, j)] * x[j]).sum::<f64>() - self.inequality_rhs[i]
    }

    /// Objective ‖R·x − z‖² + ρ² at `x`.
    pub fn objective(&self, x: &[f64]) -> f64 {
        let m = self.unknowns();
        let mut sum = self.rho2;
        for i in 0..self.r.nrows() {
            let ri: f64 = (i..m).map(|j| self.r[(i, j)] * x[j]).sum::<f64>() - self.z[i];
            sum += ri * ri;
        }
        sum
    }
}

/// A solution in scaled variables.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// Scaled coefficients.
    pub x: Vec<f64>,
    /// ‖R·x − z‖² + ρ².
    pub objective: f64,
    /// Solver iterations.
    pub iterations: u32,
    /// Bounded coefficients held at 0.
    pub at_bound: Vec<bool>,
}
