//! Time-domain dynamics: device models and the grid DAE that dae-solver integrates.

pub mod build;
pub mod device;
pub mod event;
pub mod grid;
pub mod initial_pf;
pub mod measure;
pub mod models;
pub mod output;
pub mod registry;
pub mod sim;
pub mod substitute;
pub mod testbench;
pub mod trajectory;

pub use device::{
    bus_vi, bus_vr, Device, InitError, InitVars, LocalLimit, MachineLinks, MachineOutputs,
    ParamError, Placement, Ports, Var,
};
