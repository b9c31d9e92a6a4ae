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
