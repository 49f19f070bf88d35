//! Typed errors of the integrator. Numerical failure is always one of these values, never
//! a panic.

use thiserror::Error;

/// Everything that can go wrong while building an [`crate::Integrator`] or integrating.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum DaeError {
    /// Newton's method did not converge (after all allowed step halvings, with `h` the
    /// last, smallest step size tried).
    #[error("Newton diverged at t = {t} with h = {h} after {iterations} iterations (residual max-norm {residual:e})")]
    NewtonDiverged {
        /// Time at the start of the failed step.
        t: f64,
        /// Step size of the last attempt.
        h: f64,
        /// Newton iterations spent on the last attempt.
        iterations: usize,
        /// Residual max-norm at the last iterate.
        residual: f64,
    },
    /// The Newton matrix is singular. `index` is the unknown of `z = [x; y]` (a column)
    /// where the factorisation found no pivot, or, for a numerically zero pivot, the first
    /// unknown whose Newton update came out non-finite.
    #[error("singular Jacobian (no pivot for unknown {index} of z = [x; y])")]
    SingularJacobian {
        /// Unknown (column) index in `z = [x; y]`.
        index: usize,
    },
    /// The residual produced NaN or ±∞.
    #[error("non-finite residual at t = {t}, equation {index} of [f; g]")]
    NonFinite {
        /// Time at which the residual was evaluated.
        t: f64,
        /// First non-finite equation (row of `[f; g]`).
        index: usize,
    },
    /// The requested step is below the floor [`crate::Options::h_min`] (or not a positive
    /// finite number).
    #[error("step size {h} at t = {t} is below the floor or invalid")]
    StepTooSmall {
        /// Time at the start of the step.
        t: f64,
        /// The offending step size.
        h: f64,
    },
    /// A vector or pattern does not have the size the problem declares.
    #[error("dimension mismatch for {what}: expected {expected}, found {found}")]
    DimensionMismatch {
        /// Which quantity.
        what: &'static str,
        /// Size expected from the problem.
        expected: usize,
        /// Size found.
        found: usize,
    },
    /// A Jacobian pattern entry lies outside `[f; g] × [x; y]`, or a state limit names a
    /// state that does not exist.
    #[error("index ({row}, {col}) out of range for {n} unknowns")]
    IndexOutOfRange {
        /// Row (equation) index.
        row: usize,
        /// Column (unknown) index.
        col: usize,
        /// Number of unknowns.
        n: usize,
    },
    /// An option has a value the integrator cannot work with.
    #[error("invalid option {name} = {value}")]
    InvalidOption {
        /// Option name.
        name: &'static str,
        /// Offending value.
        value: f64,
    },
    /// The sparse linear-algebra backend failed for a non-numerical reason (out of memory,
    /// index overflow).
    #[error("sparse LU backend error: {0}")]
    Backend(String),
}
