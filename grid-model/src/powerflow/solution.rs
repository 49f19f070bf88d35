//! The result of an AC power flow, as the dynamic initialisation consumes it.

/// A solved (or last-iterate) AC operating point.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PowerFlowSolution {
    /// Whether the mismatch tolerance was met.
    pub converged: bool,
    /// Newton iterations done (summed over Q-limit outer loops).
    pub iterations: usize,
    /// Largest active/reactive mismatch at the final iterate, pu.
    pub max_mismatch_pu: f64,
    /// Voltage magnitude per bus (index order of `Case::buses`), pu.
    pub vm: Vec<f64>,
    /// Voltage angle per bus, radians, relative to the case's angle reference.
    pub va: Vec<f64>,
    /// Active output per generator (index order of `Case::generators`; 0 when out of
    /// service), pu on the system base. Slack machines carry the balance.
    pub pg: Vec<f64>,
    /// Reactive output per generator, pu on the system base. Several machines at one bus
    /// share that bus's reactive power in proportion to their Q ranges (MATPOWER's rule).
    pub qg: Vec<f64>,
}
