//! The problem trait: a semi-explicit index-1 DAE
//!
//! ```text
//! x' = f(t, x, y)      (n_x differential equations)
//! 0  = g(t, x, y)      (n_y algebraic equations)
//! ```
//!
//! Unknowns are ordered `z = [x; y]` and equations `[f; g]` in the same order, so a
//! Jacobian entry `(row, col)` is `∂[f; g]_row / ∂z_col`.

/// A non-windup limit on a differential state: while the state sits at a bound and its
/// derivative points outward, the integrator holds it there (its equation becomes
/// `x_i = bound`); it is released as soon as the derivative points back inside.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StateLimit {
    /// Index of the differential state in `x`.
    pub state: usize,
    /// Lower bound (`f64::NEG_INFINITY` for none).
    pub lo: f64,
    /// Upper bound (`f64::INFINITY` for none).
    pub hi: f64,
}

/// A semi-explicit index-1 DAE with a sparse Jacobian.
///
/// The methods take `&self`: a problem is a pure function of `(t, x, y)`. Changes to the
/// problem (a switching event, a new parameter) happen between steps through `&mut` access
/// owned by the caller, followed by [`crate::Integrator::reinitialize`].
/// Implementations must not allocate in `residual` or `jacobian_values`.
pub trait DaeProblem {
    /// Number of differential unknowns `x`.
    fn n_diff(&self) -> usize;

    /// Number of algebraic unknowns `y` (and of algebraic equations `g`).
    fn n_alg(&self) -> usize;

    /// Evaluates `f(t, x, y)` into `f` (length `n_diff`) and `g(t, x, y)` into `g`
    /// (length `n_alg`).
    fn residual(&self, t: f64, x: &[f64], y: &[f64], f: &mut [f64], g: &mut [f64]);

    /// Appends the Jacobian sparsity pattern, as `(row, col)` pairs over `[f; g] × [x; y]`.
    /// Duplicates are allowed (their values are summed). Called once per
    /// [`DaeProblem::pattern_version`].
    fn jacobian_pattern(&self, pattern: &mut Vec<(usize, usize)>);

    /// Writes the Jacobian values into `values`, one per pair of
    /// [`DaeProblem::jacobian_pattern`], in the same order. Every slot must be written.
    fn jacobian_values(&self, t: f64, x: &[f64], y: &[f64], values: &mut [f64]);

    /// Identifies the current sparsity pattern. When it changes, the integrator asks for
    /// the pattern again and redoes the symbolic factorisation. Problems whose pattern
    /// never changes keep the default.
    fn pattern_version(&self) -> u64 {
        0
    }

    /// Non-windup limits on differential states (empty by default).
    fn state_limits(&self) -> &[StateLimit] {
        &[]
    }
}
