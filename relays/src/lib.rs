//! relays: protection that turns the dynamic simulator into a cascading-outage simulator.
//!
//! - [`settings`]: TOML relay settings with documented defaults;
//! - [`relay`]: the [`Relay`] trait, trips and pickup timers;
//! - [`overcurrent`], [`load_shedding`], [`generator`], [`distance`]: the relays;
//! - [`protection`]: the driver that runs a simulation on the relay grid;
//! - [`limits`]: N-1-secure branch limits;
//! - [`events`]: the event log; [`outcome`]: the paper's outcome metrics.
#![deny(missing_docs)]

pub mod distance;
pub mod error;
pub mod events;
pub mod generator;
pub mod limits;
pub mod load_shedding;
pub mod outcome;
pub mod overcurrent;
pub mod protection;
pub mod relay;
pub mod sample;
pub mod settings;

pub use error::RelayError;
pub use events::{Event, EventKind};
pub use limits::{n1_limits, n1_limits_observed, LineLimits};
pub use outcome::Outcome;
pub use protection::{run_with_protection, Protection, ProtectionState, RunEnd};
pub use relay::{Relay, RelayKind, Trip, TripTarget};
pub use sample::{GridInfo, Sample};
pub use settings::Settings;
