//! Solving the reduced problem: minimise ‖R·x − z‖² + ρ² under E·x = 0, x_j ≥ 0 and G·x ≥ 0.
//! [`problem`] states it; [`kkt`] settles it by a certified least-squares candidate where it
//! can, else by [`clarabel_qp`] polished on its active set. `active_set` (Lawson–Hanson) is
//! the independent cross-check, built only for tests (feature `test-support`).

#[cfg(any(test, feature = "test-support"))]
pub(crate) mod active_set;
pub(crate) mod clarabel_qp;
pub(crate) mod kkt;
pub(crate) mod problem;

pub(crate) use problem::ReducedProblem;

use crate::error::FitError;
use crate::linalg::QrReduction;
use faer::Mat;

/// minimise ‖A·x − b‖² subject to G·x ≥ h, with A and b given row by row (`rows`: (aᵢ, bᵢ))
/// and the inequalities as (gᵢ, hᵢ): the calibration's own solver (the columns scaled to unit
/// norm, clarabel, polished exactly on its active set) for any small constrained least squares.
///
/// # Errors
/// [`FitError::TooFewPoints`] with fewer rows than unknowns, [`FitError::Unidentifiable`]
/// when a column is all zeros, and the solver's errors.
pub fn inequality_constrained_lstsq(
    rows: &[(Vec<f64>, f64)],
    inequalities: &[(Vec<f64>, f64)],
) -> Result<Vec<f64>, FitError> {
    let m = rows.first().map_or(0, |(a, _)| a.len());
    if rows.len() < m || m == 0 {
        return Err(FitError::TooFewPoints { region: "all", points: rows.len(), unknowns: m });
    }
    let mut qr = QrReduction::new(m);
    for (a, b) in rows {
        qr.push_row(a, *b);
    }
    let scaled = qr.finish_scaled();
    if let Some(j) = scaled.norms.iter().position(|n| *n <= 0.0) {
        return Err(FitError::Unidentifiable {
            region: "all",
            reason: format!("column {j} of the design is all zeros"),
        });
    }
    // In the scaled unknowns x' = x·norms, G·x = (G·diag(1/norms))·x'.
    let g = Mat::from_fn(inequalities.len(), m, |i, j| inequalities[i].0[j] / scaled.norms[j]);
    let problem = ReducedProblem {
        r: scaled.r,
        z: scaled.z,
        rho2: scaled.rho2,
        equalities: Mat::zeros(0, m),
        bounded: vec![false; m],
        inequalities: g,
        inequality_rhs: inequalities.iter().map(|(_, h)| *h).collect(),
    };
    let (solution, _) = kkt::solve_with_clarabel(&problem)?;
    Ok(solution.x.iter().zip(&scaled.norms).map(|(x, n)| x / n).collect())
}
