//! dae-solver: an implicit-trapezoidal integrator for semi-explicit index-1 DAEs
//!
//! ```text
//! x' = f(t, x, y),   0 = g(t, x, y)
//! ```
//!
//! with sparse Jacobians (faer sparse LU, `Par::Seq`). It knows nothing about power
//! systems. Implement [`DaeProblem`], build an [`Integrator`] once (pattern and symbolic
//! factorisation), keep the trajectory in a cheap-to-clone [`DaeState`], call
//! [`Integrator::reinitialize`] at `t0` and after every change to the problem, and step
//! with [`Integrator::advance_to`]. See `docs/dae-solver.md` for the method, the Newton
//! policies, limiter and event semantics and the determinism contract.
//!
//! Exponential decay `x' = −k x` with an algebraic output `0 = y − 2x`:
//!
//! ```
//! use dae_solver::{DaeProblem, DaeState, Integrator, Options};
//!
//! struct Decay { k: f64 }
//!
//! impl DaeProblem for Decay {
//!     fn n_diff(&self) -> usize { 1 }
//!     fn n_alg(&self) -> usize { 1 }
//!     fn residual(&self, _t: f64, x: &[f64], y: &[f64], f: &mut [f64], g: &mut [f64]) {
//!         f[0] = -self.k * x[0];
//!         g[0] = y[0] - 2.0 * x[0];
//!     }
//!     fn jacobian_pattern(&self, p: &mut Vec<(usize, usize)>) {
//!         p.extend_from_slice(&[(0, 0), (1, 0), (1, 1)]);
//!     }
//!     fn jacobian_values(&self, _t: f64, _x: &[f64], _y: &[f64], v: &mut [f64]) {
//!         v.copy_from_slice(&[-self.k, -2.0, 1.0]);
//!     }
//! }
//!
//! # fn main() -> Result<(), dae_solver::DaeError> {
//! let p = Decay { k: 1.5 };
//! let mut integ = Integrator::new(&p, Options::default())?;
//! let mut state = DaeState::new(0.0, vec![1.0], vec![0.0]);
//! integ.reinitialize(&p, &mut state)?; // y = 2x, f_prev = f(0, x, y)
//! integ.advance_to(&p, &mut state, 1.0, 0.01)?;
//! assert_eq!(state.t, 1.0);
//! assert!((state.x[0] - (-1.5f64).exp()).abs() < 1e-4);
//! assert!((state.y[0] - 2.0 * state.x[0]).abs() < 1e-9);
//! # Ok(())
//! # }
//! ```
#![deny(missing_docs)]

pub mod error;
pub mod integrator;
pub mod linsolve;
pub mod options;
pub mod problem;
pub mod state;

pub use error::DaeError;
pub use integrator::{AdvanceInfo, Integrator, Stats, StepInfo};
pub use linsolve::LuKind;
pub use options::{Method, NewtonPolicy, Options};
pub use problem::{DaeProblem, StateLimit};
pub use state::{Clamp, DaeState};
