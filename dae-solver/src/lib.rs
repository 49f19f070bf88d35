//! dae-solver: an implicit-trapezoidal integrator for semi-explicit index-1 DAEs with
//! sparse Jacobians. It knows nothing about power systems.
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
