//! The integration state: a small `Clone` value that doubles as the rollout snapshot.

/// Whether a limited differential state is held at one of its bounds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Clamp {
    /// Integrated normally.
    #[default]
    Free,
    /// Held at its lower bound (`x_i = lo`).
    Lo,
    /// Held at its upper bound (`x_i = hi`).
    Hi,
}

/// The state of an integration at time `t`.
///
/// It holds only vectors of the problem size (no matrices, no factorisation), so cloning
/// it is cheap: it is the snapshot from which rollouts branch. The factorisation and
/// scratch space live in [`crate::Integrator`].
#[derive(Debug, Clone, PartialEq)]
pub struct DaeState {
    /// Current time.
    pub t: f64,
    /// Differential unknowns.
    pub x: Vec<f64>,
    /// Algebraic unknowns.
    pub y: Vec<f64>,
    /// `f(t, x, y)` at the current point, needed by the trapezoidal rule. Kept consistent
    /// by [`crate::Integrator::reinitialize`] and [`crate::Integrator::step`].
    pub f_prev: Vec<f64>,
    /// Slope of `y` over the last step, `(y_n − y_{n−1}) / h`, used to predict `y` for the
    /// next Newton solve (zero after [`crate::Integrator::reinitialize`], so no prediction
    /// crosses an event).
    pub dy_prev: Vec<f64>,
    /// Limiter flag per differential state (length `x.len()`).
    pub clamp: Vec<Clamp>,
    /// Backward-Euler damping steps still to take before returning to the trapezoidal rule.
    pub damping_steps: u32,
}

impl DaeState {
    /// A state at `t` with the given unknowns, no clamped states and no pending damping
    /// steps. `f_prev` is filled by [`crate::Integrator::reinitialize`], which must run
    /// before the first step.
    pub fn new(t: f64, x: Vec<f64>, y: Vec<f64>) -> Self {
        let (n_x, n_y) = (x.len(), y.len());
        Self {
            t,
            x,
            y,
            dy_prev: vec![0.0; n_y],
            f_prev: vec![0.0; n_x],
            clamp: vec![Clamp::Free; n_x],
            damping_steps: 0,
        }
    }

    /// Number of clamped states.
    pub fn n_clamped(&self) -> usize {
        self.clamp.iter().filter(|c| **c != Clamp::Free).count()
    }
}
