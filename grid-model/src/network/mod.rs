//! Network topology (islands), a drawing layout and the sparse bus admittance matrix.

pub mod layout;
pub mod topology;
pub mod ybus;

pub use layout::{Layout, LayoutError, LayoutOptions};
pub use topology::{Islands, Topology};
pub use ybus::{branch_flows, BranchFlow, BranchStamp, Ybus};
