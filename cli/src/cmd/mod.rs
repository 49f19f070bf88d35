//! One module per subcommand.

pub mod draw;
pub mod islands;
pub mod merge;
pub mod n1_limits;
pub mod pf;
pub mod report;
pub mod reproduce;
pub mod simulate;
pub mod sweep;
pub mod synth_dyr;

/// How a command ended when it did not fail outright.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// Done.
    Success,
    /// A power flow did not converge (already reported).
    NotConverged,
    /// A simulation collapsed before its end time (already reported, outputs written).
    Collapsed,
}
