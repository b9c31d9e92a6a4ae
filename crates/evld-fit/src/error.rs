//! The one error type of the fit crate.

/// Everything that can make a calibration impossible.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FitError {
    /// After leaving out zero-speed and zero-torque points, too few remain.
    #[error(
        "region '{region}': {points} usable points for {unknowns} unknown coefficients; at least as many points as unknowns are needed"
    )]
    TooFewPoints {
        /// Which region ("all", "constant_torque", "constant_power").
        region: &'static str,
        /// Usable points.
        points: usize,
        /// Coefficients to identify.
        unknowns: usize,
    },
    /// The points of a region cannot tell the model's terms apart.
    #[error("region '{region}': the model is unidentifiable from these points: {reason}")]
    Unidentifiable {
        /// Which region.
        region: &'static str,
        /// Why (distinct speeds and torques against speed and torque terms, rank).
        reason: String,
    },
    /// A setting is out of range.
    #[error("fit setting `{name}` = {value}: {rule}")]
    BadSetting {
        /// Setting name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The rule broken.
        rule: &'static str,
    },
    /// The QP solver did not reach `Solved`.
    #[error("the QP solver (clarabel) stopped with status {status:?} after {iterations} iterations")]
    Solver {
        /// Clarabel's status (`MaxIterations`, `PrimalInfeasible`, …), as clarabel gives it.
        status: clarabel::solver::SolverStatus,
        /// Iterations run.
        iterations: u32,
    },
    /// The QP solver solved, but a coefficient held ≥ 0 came out negative beyond its
    /// tolerance.
    #[error(
        "the QP solver (clarabel) solved in {iterations} iterations, but coefficient {coefficient} = {value:e} violates its bound ≥ 0 beyond tolerance"
    )]
    BoundViolated {
        /// The coefficient's index in the basis.
        coefficient: usize,
        /// Its value.
        value: f64,
        /// Iterations run.
        iterations: u32,
    },
    /// A one-dimensional search (Brent's method, argmin) or the test-only Lawson–Hanson
    /// solver found no answer.
    #[error("{method} for {what}: {detail} (after {iterations} iterations)")]
    Search {
        /// The method ("Brent search", "Lawson–Hanson").
        method: &'static str,
        /// What it searched for.
        what: &'static str,
        /// Why it stopped.
        detail: String,
        /// Iterations run.
        iterations: u32,
    },
    /// The QP could not be set up (dimension or settings rejected by clarabel).
    #[error("the QP could not be set up: {0}")]
    Setup(String),
    /// A point's loss or model terms are too large to square in double precision (overflow,
    /// or an efficiency so close to 0 that P·(1/η − 1) explodes).
    #[error(
        "map point {map_index} (ω = {speed_radps} rad/s, T = {torque_nm} N·m): {quantity} = {value:e} is beyond what double-precision least squares can square (limit 1e150)"
    )]
    NonFinite {
        /// Index of the point in the efficiency map.
        map_index: usize,
        /// Its speed [rad/s].
        speed_radps: f64,
        /// Its torque [N·m].
        torque_nm: f64,
        /// What overflowed ("the SEM loss", "model term k_w").
        quantity: String,
        /// The value.
        value: f64,
    },
    /// The solution is not finite: the data are too extreme to fit in double precision.
    #[error("the fitted coefficients are not finite ({0}); the map's values are too extreme to fit")]
    NonFiniteSolution(String),
    /// A model term is malformed.
    #[error("model term '{term}': {reason}")]
    BadTerm {
        /// The term as written.
        term: String,
        /// What is wrong.
        reason: String,
    },
    /// A linear-algebra step failed (singular KKT system, SVD not converging).
    #[error("linear algebra: {0}")]
    LinearAlgebra(String),
}
