//! dae-solver: an implicit-trapezoidal integrator for semi-explicit index-1 DAEs with
//! sparse Jacobians. It knows nothing about power systems.
#![deny(missing_docs)]

pub mod problem;

pub use problem::{DaeProblem, StateLimit};
