//! The policy-switch error type.

/// Errors of the MDP simulator and the switching engine.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SwitchError {
    /// The simulation could not be set up or restarted.
    #[error(transparent)]
    Sim(#[from] grid_model::dynamics::sim::SimError),
    /// Protection failed.
    #[error(transparent)]
    Relay(#[from] relays::RelayError),
    /// A policy failed.
    #[error(transparent)]
    Policy(#[from] ras_policies::PolicyError),
    /// An event of the contingency does not fit the case.
    #[error(transparent)]
    Event(#[from] grid_model::dynamics::event::EventError),
    /// Invalid configuration.
    #[error("{0}")]
    Config(String),
}
