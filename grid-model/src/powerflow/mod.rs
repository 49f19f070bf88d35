//! Newton–Raphson AC power flow and DC power flow.

mod solution;

pub use solution::PowerFlowSolution;
