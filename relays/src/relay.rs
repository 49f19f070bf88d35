//! The relay interface: evaluated on the relay grid, a relay reads a [`Sample`] and returns
//! trips with their cause. Relay state (timers, integrators) lives in the relay itself, which
//! is `Clone`, so a simulation and its protection can be snapshotted together.

use std::fmt;

use crate::sample::{GridInfo, Sample};

/// The kinds of relays.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RelayKind {
    /// Branch inverse-time overcurrent (integral element).
    Overcurrent,
    /// Branch instantaneous overcurrent.
    InstantaneousOvercurrent,
    /// Under-voltage load shedding.
    Uvls,
    /// Under-frequency load shedding.
    Ufls,
    /// Generator over- or under-speed.
    GenSpeed,
    /// Generator loss of synchronism.
    LossOfSync,
    /// Generator terminal under-voltage.
    GenUndervoltage,
    /// Distance zone 1.
    Distance,
}

impl fmt::Display for RelayKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = match self {
            RelayKind::Overcurrent => "overcurrent",
            RelayKind::InstantaneousOvercurrent => "instantaneous_overcurrent",
            RelayKind::Uvls => "uvls",
            RelayKind::Ufls => "ufls",
            RelayKind::GenSpeed => "gen_speed",
            RelayKind::LossOfSync => "loss_of_sync",
            RelayKind::GenUndervoltage => "gen_undervoltage",
            RelayKind::Distance => "distance",
        };
        f.write_str(s)
    }
}

/// What a relay operation disconnects.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TripTarget {
    /// Open branch `k`.
    Branch(usize),
    /// Trip generator `g` (case index).
    Generator(usize),
    /// Shed `fraction` of load `k`'s initial demand.
    ShedLoad {
        /// Load index.
        load: usize,
        /// Fraction of the initial demand.
        fraction: f64,
    },
}

/// A relay operation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trip {
    /// What it disconnects.
    pub target: TripTarget,
    /// Which relay operated.
    pub relay: RelayKind,
    /// The measured quantity that made it operate (pu, Hz, rad or s as the relay defines).
    pub value: f64,
}

/// A protection function over a set of elements.
pub trait Relay {
    /// Evaluates the relay at one relay-grid point, `dt` after the previous one, pushing
    /// operations onto `trips`. Must not allocate except when pushing a trip.
    fn evaluate(&mut self, grid: &GridInfo, s: &Sample, dt: f64, trips: &mut Vec<Trip>);
}

/// Definite-time pickup timer sampled on the relay grid: it operates at the first grid
/// point where the condition has held for `delay` since it was first seen, and resets as
/// soon as the condition clears.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PickupTimer {
    /// Time the condition has held, s; `None` when not picked up.
    pub elapsed: Option<f64>,
}

/// Tolerance on timer comparisons, s (grid times are sums of floating-point intervals).
const TIME_EPS: f64 = 1e-9;

impl PickupTimer {
    /// Updates with the condition at this grid point; returns whether the timer operates.
    pub fn update(&mut self, active: bool, dt: f64, delay: f64) -> bool {
        if !active {
            self.elapsed = None;
            return false;
        }
        let e = self.elapsed.map_or(0.0, |e| e + dt);
        self.elapsed = Some(e);
        e >= delay - TIME_EPS
    }

    /// Clears the timer (after an operation, so the next one needs a full delay).
    pub fn reset(&mut self) {
        self.elapsed = None;
    }
}
