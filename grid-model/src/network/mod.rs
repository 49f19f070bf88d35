//! Network topology (islands) and the sparse bus admittance matrix.

pub mod topology;
pub mod ybus;

pub use topology::{Islands, Topology};
pub use ybus::{branch_flows, BranchFlow, BranchStamp, Ybus};
