//! Time-domain dynamics: device models and the grid DAE that dae-solver integrates.

pub mod device;
pub mod models;

pub use device::{Device, InitError, InitVars, LocalLimit, Ports, Var};
